//! `tether export LOG -o FILE.mcap`: a mission's event log as an MCAP file in the ROS 2 profile
//! (`ros2msg` schemas, `cdr` messages, log time = mission time), on the topics `--ros2`
//! publishes live (`protocol::ros2::Translator`), so Foxglove and `ros2 bag` tools open it.

use crate::cli::ExportArgs;
use crate::exit::{CliError, EXIT_OK, read_input};
use crate::mcap::{ChannelSpec, McapWriter};
use protocol::ros2::{Topic, Translator};

pub fn run(args: &ExportArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    let text = read_input(&args.events, "event log")?;
    let lines = crate::trace::parse_lines(&text)
        .map_err(|e| CliError::Input(format!("{}: {e}", args.events.display())))?;
    if !matches!(lines.first(), Some((l, _)) if matches!(l.event, protocol::Event::MissionStart { .. }))
    {
        return Err(CliError::Input(format!(
            "{}: not a mission's log (its first line is not mission_start)",
            args.events.display()
        )));
    }
    let cannot =
        |e: std::io::Error| CliError::Input(format!("cannot write {}: {e}", args.out.display()));
    let file = std::fs::File::create(&args.out).map_err(cannot)?;
    let mut w = McapWriter::new(std::io::BufWriter::new(file), "ros2").map_err(cannot)?;
    let mut ids = std::collections::BTreeMap::new();
    let mut tr = Translator::default();
    for (line, json) in &lines {
        let ns = (line.t.max(0.0) * 1e9).round() as u64;
        for (topic, bytes) in tr.line(line, json) {
            let id = match ids.get(&topic) {
                Some(&id) => id,
                None => {
                    let id = w.channel(&channel(topic)).map_err(cannot)?;
                    ids.insert(topic, id);
                    id
                }
            };
            w.message(id, ns, &bytes).map_err(cannot)?;
        }
    }
    let counts = w.counts();
    w.finish().map_err(cannot)?;
    let total: u64 = counts.values().sum();
    writeln!(
        out,
        "wrote {} ({total} messages on {} topics)",
        args.out.display(),
        counts.len()
    )?;
    Ok(EXIT_OK)
}

/// A topic's MCAP channel in the ROS 2 profile.
fn channel(topic: Topic) -> ChannelSpec {
    let ty = topic.ros_type();
    ChannelSpec {
        topic: topic.name().to_string(),
        schema_name: ty.name.to_string(),
        schema_encoding: "ros2msg".into(),
        schema: ty.definition.to_string(),
        message_encoding: "cdr".into(),
    }
}
