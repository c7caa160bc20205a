//! Printing results: one JSON object on stdout with `--json`, a readable summary otherwise.

use serde::Serialize;
use std::io::Write;

/// Writes one line to stdout (see `outln!`): exits 0 when the reader has gone away (a closed
/// pipe is not an error of ours), exits 2 with one error line on any other failure.
pub fn write_stdout_line(args: std::fmt::Arguments<'_>) {
    let mut out = std::io::stdout().lock();
    if let Err(error) = out.write_fmt(args).and_then(|()| out.write_all(b"\n")).and_then(|()| out.flush()) {
        if error.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: writing to stdout: {error}");
        std::process::exit(2);
    }
}

/// Prints `value` as one JSON line (with `--json`) or as `key: value` lines for people.
pub fn emit<T: Serialize>(json: bool, value: &T) -> anyhow::Result<()> {
    let value = serde_json::to_value(value)?;
    if json {
        outln!("{}", serde_json::to_string(&value)?);
    } else if let serde_json::Value::Object(map) = &value {
        for (key, v) in map {
            match v {
                serde_json::Value::String(s) => outln!("{key}: {s}"),
                other => outln!("{key}: {other}"),
            }
        }
    } else {
        outln!("{value:#}");
    }
    Ok(())
}

pub use ferrobot_core::machine::MachineInfo;
