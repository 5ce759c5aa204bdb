//! What an MCAP file holds — schemas, channels, message counts, time range — read from any
//! file a user gives (`teleassist mcap-info`), hostile ones included.
//!
//! The reader streams records through `mcap`'s sans-io `LinearReader` with a record length
//! limit of the file's size (so a 17-byte file claiming an exabyte record is an error, not an
//! allocation), checks that every message names a known channel and every channel a known
//! schema, and keeps only per-channel counters. Compressed chunks are an error naming the
//! compression: the `mcap` dependency is built without zstd/lz4.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;

/// Largest record the reader accepts whatever the file size, bytes (a trial's largest
/// record, a chunk, is about 1 MiB).
pub const MAX_RECORD_BYTES: usize = 1 << 30;

/// An MCAP file that could not be read; `source_name` is its path.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{source_name}: {kind}")]
pub struct McapReadError {
    pub source_name: String,
    pub kind: McapReadErrorKind,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum McapReadErrorKind {
    #[error("cannot read the file: {0}")]
    Io(String),
    #[error(
        "a chunk is compressed with `{0}`; this build reads uncompressed MCAP only (rewrite \
         the file without chunk compression, e.g. with the `mcap` command-line tool)"
    )]
    UnsupportedCompression(String),
    #[error(
        "a record (opcode {opcode:#04x}) claims {len} bytes, more than the {limit} the file \
         can hold (truncated or corrupt)"
    )]
    RecordTooLong { opcode: u8, len: u64, limit: usize },
    #[error("the file ends inside a record (truncated?)")]
    Truncated,
    #[error(
        "a record (opcode {opcode:#04x}) in a chunk claims {len} bytes, the chunk has {left} left"
    )]
    ChunkRecordTooLong { opcode: u8, len: u64, left: usize },
    #[error("not a valid MCAP file: {0}")]
    Invalid(String),
    #[error("message {sequence} names channel {channel}, which no channel record defines")]
    UnknownChannel { sequence: u32, channel: u16 },
    #[error("channel {channel} (`{topic}`) names schema {schema}, which no schema record defines")]
    UnknownSchema {
        channel: u16,
        topic: String,
        schema: u16,
    },
    #[error("{what} {id} is defined twice with different contents")]
    Redefined { what: &'static str, id: u16 },
}

/// A schema record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SchemaInfo {
    pub id: u16,
    pub name: String,
    pub encoding: String,
    /// Length of the schema text, bytes.
    pub data_bytes: usize,
}

/// A channel with its messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    pub id: u16,
    pub topic: String,
    /// 0: no schema.
    pub schema_id: u16,
    pub message_encoding: String,
    pub messages: u64,
    /// Smallest and largest log time of its messages, ns.
    pub first_ns: Option<u64>,
    pub last_ns: Option<u64>,
}

/// What a file holds (schemas and channels by id).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct McapInfo {
    pub profile: String,
    pub library: String,
    pub schemas: Vec<SchemaInfo>,
    pub channels: Vec<ChannelInfo>,
    pub messages: u64,
    /// Smallest and largest log time, ns.
    pub start_ns: Option<u64>,
    pub end_ns: Option<u64>,
    /// Names of the metadata records.
    pub metadata: Vec<String>,
}

impl McapInfo {
    /// The schema of a channel, if it has one.
    pub fn schema_of(&self, channel: &ChannelInfo) -> Option<&SchemaInfo> {
        self.schemas.iter().find(|s| s.id == channel.schema_id)
    }

    /// The channel on `topic` (the first, if several).
    pub fn channel(&self, topic: &str) -> Option<&ChannelInfo> {
        self.channels.iter().find(|c| c.topic == topic)
    }

    /// Aligned text (the CLI's `mcap-info` output).
    pub fn render(&self) -> String {
        let secs =
            |ns: Option<u64>| ns.map_or("-".to_string(), |t| format!("{:.3}", t as f64 * 1e-9));
        let mut s = format!(
            "library                     {}\nprofile                     {}\nmessages                    {}\ntime range                  {} – {} s\n",
            self.library,
            if self.profile.is_empty() {
                "-"
            } else {
                &self.profile
            },
            self.messages,
            secs(self.start_ns),
            secs(self.end_ns),
        );
        s += &format!("schemas                     {}\n", self.schemas.len());
        for schema in &self.schemas {
            s += &format!(
                "  {:<4} {:<30} {} ({} bytes)\n",
                schema.id, schema.name, schema.encoding, schema.data_bytes
            );
        }
        s += &format!("channels                    {}\n", self.channels.len());
        for c in &self.channels {
            let schema = self.schema_of(c).map_or("-", |s| s.name.as_str());
            s += &format!(
                "  {:<4} {:<24} {:<30} {:<6} {:>7} msgs  {} – {} s\n",
                c.id,
                c.topic,
                schema,
                c.message_encoding,
                c.messages,
                secs(c.first_ns),
                secs(c.last_ns)
            );
        }
        if !self.metadata.is_empty() {
            s += &format!("metadata                    {}\n", self.metadata.join(", "));
        }
        s
    }
}

/// Reads the file at `path` (module documentation).
pub fn read_mcap_info(path: &Path) -> Result<McapInfo, McapReadError> {
    let name = path.display().to_string();
    let io = |e: std::io::Error| McapReadError {
        source_name: name.clone(),
        kind: McapReadErrorKind::Io(e.to_string()),
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let size = file.metadata().map_err(io)?.len();
    inspect_mcap(file, size, &name)
}

/// Reads MCAP bytes of `size` bytes in all from `source` (module documentation);
/// `source_name` names it in errors.
pub fn inspect_mcap<R: Read>(
    mut source: R,
    size: u64,
    source_name: &str,
) -> Result<McapInfo, McapReadError> {
    use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
    let error = |kind| McapReadError {
        source_name: source_name.to_string(),
        kind,
    };
    let limit = usize::try_from(size)
        .unwrap_or(usize::MAX)
        .min(MAX_RECORD_BYTES);
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_record_length_limit(limit)
            // Whole chunks, split below: mcap 0.26's in-chunk reader underflows on a record
            // longer than its chunk (found by fuzz/fuzz_targets/mcap_reader.rs).
            .with_emit_chunks(true),
    );
    let mut state = Tally::default();
    let mut at_eof = false;
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| error(classify(e, limit)))? {
            LinearReadEvent::ReadRequest(need) => {
                if at_eof {
                    return Err(error(McapReadErrorKind::Truncated));
                }
                // Never more than the limit at once (a hint beyond it is an error later).
                let buf = reader.insert(need.min(limit.max(1)));
                let n = read_some(&mut source, buf)
                    .map_err(|e| error(McapReadErrorKind::Io(e.to_string())))?;
                at_eof = n == 0;
                reader.notify_read(n);
            }
            LinearReadEvent::Record { data, opcode } => {
                at_eof = false;
                if !NEEDED_OPCODES.contains(&opcode) {
                    continue;
                }
                let record =
                    mcap::parse_record(opcode, data).map_err(|e| error(classify(e, limit)))?;
                if let mcap::records::Record::Chunk { header, data } = record {
                    if !header.compression.is_empty() {
                        return Err(error(McapReadErrorKind::UnsupportedCompression(
                            header.compression,
                        )));
                    }
                    for inner in ChunkRecords(&data) {
                        let (opcode, body) = inner.map_err(error)?;
                        if !NEEDED_OPCODES.contains(&opcode) {
                            continue;
                        }
                        let record = mcap::parse_record(opcode, body)
                            .map_err(|e| error(classify(e, limit)))?;
                        state.take(record).map_err(error)?;
                    }
                } else {
                    state.take(record).map_err(error)?;
                }
            }
        }
    }
    let Tally {
        mut info,
        schemas,
        channels,
    } = state;
    info.schemas = schemas.into_values().collect();
    info.channels = channels.into_values().collect();
    Ok(info)
}

/// Header, schema, channel, message, chunk, metadata: the only records parsed. The others
/// are skipped unparsed (mcap 0.26's attachment parser slices before checking the length,
/// found by the fuzz target).
const NEEDED_OPCODES: [u8; 6] = [0x01, 0x03, 0x04, 0x05, 0x06, 0x0C];

/// The records of an uncompressed chunk, each bounded by what is left of the chunk.
struct ChunkRecords<'a>(&'a [u8]);

impl<'a> Iterator for ChunkRecords<'a> {
    type Item = Result<(u8, &'a [u8]), McapReadErrorKind>;

    fn next(&mut self) -> Option<Self::Item> {
        let (&opcode, rest) = self.0.split_first()?;
        let (len, rest) = match rest.split_first_chunk::<8>() {
            Some((len, rest)) => (u64::from_le_bytes(*len), rest),
            None => {
                self.0 = &[];
                return Some(Err(McapReadErrorKind::Truncated));
            }
        };
        match usize::try_from(len).ok().filter(|&n| n <= rest.len()) {
            Some(n) => {
                self.0 = &rest[n..];
                Some(Ok((opcode, &rest[..n])))
            }
            None => {
                self.0 = &[];
                Some(Err(McapReadErrorKind::ChunkRecordTooLong {
                    opcode,
                    len,
                    left: rest.len(),
                }))
            }
        }
    }
}

/// Schemas, channels and counters so far.
#[derive(Default)]
struct Tally {
    info: McapInfo,
    schemas: BTreeMap<u16, SchemaInfo>,
    channels: BTreeMap<u16, ChannelInfo>,
}

impl Tally {
    fn take(&mut self, record: mcap::records::Record) -> Result<(), McapReadErrorKind> {
        let info = &mut self.info;
        match record {
            mcap::records::Record::Header(h) => {
                info.profile = h.profile;
                info.library = h.library;
            }
            mcap::records::Record::Schema { header, data } => {
                let schema = SchemaInfo {
                    id: header.id,
                    name: header.name,
                    encoding: header.encoding,
                    data_bytes: data.len(),
                };
                define(&mut self.schemas, "schema", header.id, schema, |a, b| {
                    a == b
                })?;
            }
            mcap::records::Record::Channel(c) => {
                if c.schema_id != 0 && !self.schemas.contains_key(&c.schema_id) {
                    return Err(McapReadErrorKind::UnknownSchema {
                        channel: c.id,
                        topic: c.topic,
                        schema: c.schema_id,
                    });
                }
                let channel = ChannelInfo {
                    id: c.id,
                    topic: c.topic,
                    schema_id: c.schema_id,
                    message_encoding: c.message_encoding,
                    messages: 0,
                    first_ns: None,
                    last_ns: None,
                };
                define(&mut self.channels, "channel", c.id, channel, |a, b| {
                    (&a.topic, a.schema_id, &a.message_encoding)
                        == (&b.topic, b.schema_id, &b.message_encoding)
                })?;
            }
            mcap::records::Record::Message { header, .. } => {
                let Some(c) = self.channels.get_mut(&header.channel_id) else {
                    return Err(McapReadErrorKind::UnknownChannel {
                        sequence: header.sequence,
                        channel: header.channel_id,
                    });
                };
                let t = header.log_time;
                c.messages += 1;
                c.first_ns = Some(c.first_ns.map_or(t, |f| f.min(t)));
                c.last_ns = Some(c.last_ns.map_or(t, |l| l.max(t)));
                info.messages += 1;
                info.start_ns = Some(info.start_ns.map_or(t, |f| f.min(t)));
                info.end_ns = Some(info.end_ns.map_or(t, |l| l.max(t)));
            }
            mcap::records::Record::Metadata(m) => info.metadata.push(m.name),
            _ => {}
        }
        Ok(())
    }
}

/// Fills as much of `buf` as the source gives in one read (retrying interruptions).
fn read_some<R: Read>(source: &mut R, buf: &mut [u8]) -> std::io::Result<usize> {
    loop {
        match source.read(buf) {
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            other => return other,
        }
    }
}

/// Keeps a schema or channel; a repeat (summary section) must be identical, counters aside.
fn define<T>(
    map: &mut BTreeMap<u16, T>,
    what: &'static str,
    id: u16,
    value: T,
    same: impl Fn(&T, &T) -> bool,
) -> Result<(), McapReadErrorKind> {
    match map.get(&id) {
        Some(existing) if same(existing, &value) => Ok(()),
        Some(_) => Err(McapReadErrorKind::Redefined { what, id }),
        None => {
            map.insert(id, value);
            Ok(())
        }
    }
}

fn classify(e: mcap::McapError, limit: usize) -> McapReadErrorKind {
    match e {
        mcap::McapError::RecordTooLarge { opcode, len } => {
            McapReadErrorKind::RecordTooLong { opcode, len, limit }
        }
        mcap::McapError::UnsupportedCompression(name) => {
            McapReadErrorKind::UnsupportedCompression(name)
        }
        mcap::McapError::UnexpectedEof | mcap::McapError::UnexpectedEoc => {
            McapReadErrorKind::Truncated
        }
        other => McapReadErrorKind::Invalid(other.to_string()),
    }
}
