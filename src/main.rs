//! The `wishbone` command line: parse, dispatch to a subcommand in [`cli`], map errors to
//! exit codes. Errors print as one line; exit code 2 for bad input, 1 for a diverged run or
//! a failed expectation.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    // A closed pipe (`wishbone … | head`) ends the process quietly, as for other Unix tools,
    // instead of a panic in println!.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let args = cli::Cli::parse();
    cli::set_quiet(args.quiet);
    // Ctrl-C stops the simulation at its next step; the error path then closes every output
    // (a rerun recording gets its footer) before the process exits.
    let _ = ctrlc::set_handler(|| {
        wishbone::experiment::simulate::INTERRUPT.store(true, std::sync::atomic::Ordering::Relaxed)
    });
    match args.cmd.run() {
        Ok(code) => code,
        Err(e) => {
            // One line, whatever the underlying library wrote.
            eprintln!("error: {}", e.to_string().replace('\n', " "));
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
