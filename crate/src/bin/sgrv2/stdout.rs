//! Standard output that ends the process quietly when its reader has gone (`sgrv2 info | head`), as
//! Unix tools do, instead of panicking as `println!` would.

use std::io::{ErrorKind, Write};

/// Writes `text` to standard output; exits with status 0 if the pipe is closed.
pub fn write(text: std::fmt::Arguments) {
    let mut out = std::io::stdout().lock();
    let written = out.write_fmt(text).and_then(|()| out.flush());
    match written {
        Ok(()) => {}
        Err(e) if e.kind() == ErrorKind::BrokenPipe => std::process::exit(0),
        Err(e) => {
            eprintln!("error: standard output: {e}");
            std::process::exit(1)
        }
    }
}
