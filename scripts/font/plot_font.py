"""Build assets/PlotSans.ttf, the PNG plots' font, from DejaVu Sans (assets/DejaVuSans.ttf).

plotters 0.3.7 draws each glyph's ink at the pen position and drops its left side bearing
(its ab_glyph text path places the glyph's pixel box, whose left edge is the ink's, at the
pen), so narrow gaps close: "wheel" reads "whed". Every simple glyph here gets a three-point
contour of zero area at its origin (0, 0): the ink box then starts at the origin and the
glyph lands where the font puts it. Nothing visible changes. Hinting is dropped (ab_glyph
does not hint, and the new points would renumber the phantom points the bytecode uses).
The family is renamed, as the Bitstream Vera licence asks of a modified font.

    pip install fonttools && python3 scripts/font/plot_font.py
"""

from pathlib import Path

from fontTools.ttLib import TTFont
from fontTools.ttLib.tables import ttProgram

ROOT = Path(__file__).resolve().parents[2]
font = TTFont(ROOT / "assets" / "DejaVuSans.ttf")
glyf = font["glyf"]
for name in font.getGlyphOrder():
    g = glyf[name]
    if g.isComposite() or g.numberOfContours <= 0:
        continue
    g.coordinates.extend([(0, 0), (0, 0), (0, 0)])
    g.endPtsOfContours.append(len(g.coordinates) - 1)
    g.flags.extend([1, 1, 1])
    g.numberOfContours += 1
    g.program = ttProgram.Program()
    g.program.fromBytecode(b"")
    g.recalcBounds(glyf)
for table in ("fpgm", "prep", "cvt ", "hdmx", "LTSH", "VDMX"):
    if table in font:
        del font[table]
for rec in font["name"].names:
    if rec.nameID in (1, 3, 4, 6, 16):
        old = rec.toUnicode()
        rec.string = old.replace("DejaVu Sans", "Wishbone Plot Sans").replace(
            "DejaVuSans", "WishbonePlotSans"
        )
font.save(ROOT / "assets" / "PlotSans.ttf")
print("wrote", ROOT / "assets" / "PlotSans.ttf")
