"""Serve this folder on 127.0.0.1:8000 with CORS, so the rerun web viewer (another port)
can open a recording from it: `?url=http://127.0.0.1:8000/FILE.rrd` (see shoot.js)."""
import http.server, sys
class H(http.server.SimpleHTTPRequestHandler):
    def end_headers(self):
        self.send_header("Access-Control-Allow-Origin", "*")
        super().end_headers()
http.server.ThreadingHTTPServer(("127.0.0.1", 8000), H).serve_forever()
