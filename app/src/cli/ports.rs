//! `imulab ports`: the serial ports, with USB VID:PID, product and manufacturer.

use super::common::write_stdout;
use crate::live;

/// `imulab ports`: one `path  description` line per port, or a JSON array of
/// `{"path":…,"description":…}` with `json`.
pub fn run(json: bool) -> Result<(), String> {
    let ports = live::list_serial_ports();
    if json {
        let list: Vec<serde_json::Value> = ports
            .iter()
            .map(
                |(path, description)| serde_json::json!({"path": path, "description": description}),
            )
            .collect();
        let text = serde_json::to_string(&list).map_err(|e| e.to_string())?;
        return write_stdout(&text);
    }
    if ports.is_empty() {
        eprintln!("no serial ports found");
        return Ok(());
    }
    let width = ports.iter().map(|(p, _)| p.len()).max().unwrap_or(0);
    let text: Vec<String> = ports
        .iter()
        .map(|(path, description)| format!("{path:width$}  {description}"))
        .collect();
    write_stdout(&text.join("\n"))
}
