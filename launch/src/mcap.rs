//! A small MCAP writer (the format Foxglove and `ros2 bag` read; mcap.dev/spec): the records
//! tether needs — header, schemas, channels, messages, and a summary with the statistics —
//! unchunked and uncompressed, so the file is written in one pass in bounded memory.

use std::collections::BTreeMap;
use std::io::{self, Write};

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// Record opcodes.
const HEADER: u8 = 0x01;
const FOOTER: u8 = 0x02;
const SCHEMA: u8 = 0x03;
const CHANNEL: u8 = 0x04;
const MESSAGE: u8 = 0x05;
const STATISTICS: u8 = 0x0B;
const DATA_END: u8 = 0x0F;

/// A record's fields, as MCAP lays them out (little endian, strings and byte arrays with a
/// u32 length, maps with a u32 byte length).
#[derive(Default)]
struct Fields(Vec<u8>);

impl Fields {
    fn u16(mut self, v: u16) -> Self {
        self.0.extend(v.to_le_bytes());
        self
    }
    fn u32(mut self, v: u32) -> Self {
        self.0.extend(v.to_le_bytes());
        self
    }
    fn u64(mut self, v: u64) -> Self {
        self.0.extend(v.to_le_bytes());
        self
    }
    fn str(self, s: &str) -> Self {
        self.bytes(s.as_bytes())
    }
    fn bytes(mut self, b: &[u8]) -> Self {
        self.0.extend((b.len() as u32).to_le_bytes());
        self.0.extend(b);
        self
    }
    fn raw(mut self, b: &[u8]) -> Self {
        self.0.extend(b);
        self
    }
    fn map(mut self, entries: &[u8]) -> Self {
        self.0.extend((entries.len() as u32).to_le_bytes());
        self.0.extend(entries);
        self
    }
}

/// A channel: its topic, its schema's name, encoding and text, and its message encoding.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelSpec {
    pub topic: String,
    pub schema_name: String,
    pub schema_encoding: String,
    pub schema: String,
    pub message_encoding: String,
}

/// Writes an MCAP file to `W`; channels are declared on first use.
pub struct McapWriter<W: Write> {
    out: W,
    written: u64,
    channels: Vec<ChannelSpec>,
    /// Schema id per schema name (ids from 1).
    schemas: BTreeMap<String, u16>,
    counts: BTreeMap<u16, u64>,
    span: Option<(u64, u64)>,
    /// The summary's copies of every schema and channel record.
    summary: Vec<u8>,
}

impl<W: Write> McapWriter<W> {
    /// Starts the file with `profile` (e.g. "ros2").
    pub fn new(mut out: W, profile: &str) -> io::Result<Self> {
        out.write_all(MAGIC)?;
        let mut w = Self {
            out,
            written: MAGIC.len() as u64,
            channels: Vec::new(),
            schemas: BTreeMap::new(),
            counts: BTreeMap::new(),
            span: None,
            summary: Vec::new(),
        };
        let library = format!("tether {}", protocol::VERSION);
        w.record(HEADER, Fields::default().str(profile).str(&library))?;
        Ok(w)
    }

    fn record(&mut self, op: u8, f: Fields) -> io::Result<()> {
        let bytes = encode(op, &f.0);
        self.out.write_all(&bytes)?;
        self.written += bytes.len() as u64;
        Ok(())
    }

    /// The channel id of `spec`, declaring it (and its schema) the first time.
    pub fn channel(&mut self, spec: &ChannelSpec) -> io::Result<u16> {
        if let Some(i) = self.channels.iter().position(|c| c == spec) {
            return Ok(i as u16 + 1);
        }
        let schema = match self.schemas.get(&spec.schema_name) {
            Some(&id) => id,
            None => {
                let id = self.schemas.len() as u16 + 1;
                self.schemas.insert(spec.schema_name.clone(), id);
                let f = Fields::default()
                    .u16(id)
                    .str(&spec.schema_name)
                    .str(&spec.schema_encoding)
                    .bytes(spec.schema.as_bytes());
                self.summary.extend(encode(SCHEMA, &f.0));
                self.record(SCHEMA, f)?;
                id
            }
        };
        self.channels.push(spec.clone());
        let id = self.channels.len() as u16;
        let f = Fields::default()
            .u16(id)
            .u16(schema)
            .str(&spec.topic)
            .str(&spec.message_encoding)
            .map(&[]);
        self.summary.extend(encode(CHANNEL, &f.0));
        self.record(CHANNEL, f)?;
        Ok(id)
    }

    /// One message on `channel` at `time_ns` (log and publish time).
    pub fn message(&mut self, channel: u16, time_ns: u64, data: &[u8]) -> io::Result<()> {
        let n = self.counts.entry(channel).or_insert(0);
        let sequence = *n as u32;
        *n += 1;
        self.span = Some(match self.span {
            None => (time_ns, time_ns),
            Some((a, b)) => (a.min(time_ns), b.max(time_ns)),
        });
        let f = Fields::default()
            .u16(channel)
            .u32(sequence)
            .u64(time_ns)
            .u64(time_ns)
            .raw(data);
        self.record(MESSAGE, f)
    }

    /// Messages written so far per topic.
    pub fn counts(&self) -> BTreeMap<String, u64> {
        self.counts
            .iter()
            .map(|(&id, &n)| (self.channels[id as usize - 1].topic.clone(), n))
            .collect()
    }

    /// Ends the data section, writes the summary (schemas, channels, statistics) and the
    /// footer. CRCs are written as 0: "not computed", which readers accept.
    pub fn finish(mut self) -> io::Result<W> {
        self.record(DATA_END, Fields::default().u32(0))?;
        let summary_start = self.written;
        let mut counts = Vec::new();
        for (&id, &n) in &self.counts {
            counts.extend(id.to_le_bytes());
            counts.extend(n.to_le_bytes());
        }
        let (first, last) = self.span.unwrap_or((0, 0));
        let stats = Fields::default()
            .u64(self.counts.values().sum())
            .u16(self.schemas.len() as u16)
            .u32(self.channels.len() as u32)
            .u32(0)
            .u32(0)
            .u32(0)
            .u64(first)
            .u64(last)
            .map(&counts);
        let mut summary = std::mem::take(&mut self.summary);
        summary.extend(encode(STATISTICS, &stats.0));
        self.out.write_all(&summary)?;
        self.written += summary.len() as u64;
        self.record(FOOTER, Fields::default().u64(summary_start).u64(0).u32(0))?;
        self.out.write_all(MAGIC)?;
        self.out.flush()?;
        Ok(self.out)
    }
}

fn encode(op: u8, content: &[u8]) -> Vec<u8> {
    let mut b = Vec::with_capacity(9 + content.len());
    b.push(op);
    b.extend((content.len() as u64).to_le_bytes());
    b.extend(content);
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_is_magic_records_and_magic() {
        let spec = ChannelSpec {
            topic: "/a".into(),
            schema_name: "std_msgs/msg/String".into(),
            schema_encoding: "ros2msg".into(),
            schema: "string data\n".into(),
            message_encoding: "cdr".into(),
        };
        let mut w = McapWriter::new(Vec::new(), "ros2").unwrap();
        let c = w.channel(&spec).unwrap();
        assert_eq!(w.channel(&spec).unwrap(), c, "declared once");
        w.message(c, 5, b"xyz").unwrap();
        let counts = w.counts();
        let b = w.finish().unwrap();
        assert_eq!(&b[..8], MAGIC);
        assert_eq!(&b[b.len() - 8..], MAGIC);
        assert_eq!(b[8], HEADER);
        assert_eq!(counts["/a"], 1);
        // The footer (1 + 8 + 20 bytes before the closing magic) points at the summary, which
        // starts with the schema record.
        let footer = &b[b.len() - 8 - 29..b.len() - 8];
        assert_eq!(footer[0], FOOTER);
        let start = u64::from_le_bytes(footer[9..17].try_into().unwrap()) as usize;
        assert_eq!(b[start], SCHEMA);
    }
}
