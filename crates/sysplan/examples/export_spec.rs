//! Reads a spec and writes it in every export format next to OUT_STEM:
//! `cargo run -p ferrobot-sysplan --example export_spec -- specs/delivery_robot.yaml /tmp/delivery`.

use ferrobot_sysplan::{ExportFormat, Format, export, read_spec};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (Some(input), Some(stem)) = (args.next(), args.next()) else {
        return Err("usage: export_spec SPEC.yaml OUT_STEM".into());
    };
    let text = std::fs::read_to_string(&input)?;
    let spec = read_spec(&text, Format::of_path(input.as_ref()), &input)?;
    for format in ExportFormat::ALL {
        let path = format!("{stem}.{}", format.extension());
        let bytes = export(&spec, format)?;
        println!("{path}: {} bytes", bytes.len());
        std::fs::write(path, bytes)?;
    }
    Ok(())
}
