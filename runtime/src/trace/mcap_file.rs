//! The MCAP container, written by nbh's own code (the records of the MCAP spec, v0): the magic
//! and header, schemas and channels, chunks of message records with their message indexes, and
//! at the end the data-end record, the summary (schemas and channels again, statistics, chunk
//! indexes, summary offsets), the footer and the magic.
//!
//! Why not the `mcap` crate's writer: it streams every message through two CRC writers and a
//! zstd stream, copying it three times, and leaves zstd to find the repeats; here a chunk's
//! records are appended to one reused buffer (the caller encodes each message in place,
//! [`McapFile::message`]) while their repeats are noted ([`ChunkCompressor`]), then the chunk is
//! checksummed and compressed at once, as one zstd frame, into a second reused buffer.
//!
//! Guarantees: the records are the ones the `mcap` crate writes, field for field and in the same
//! order (schema and channel records inside the next chunk, ids from 1, schemas with the same
//! content shared); without compression the bytes are the crate's (`runtime/tests/traces.rs`
//! checks it). Chunks carry the CRC of their uncompressed records, the data-end record the CRC
//! of the data section, the footer the CRC of the summary. Output is written forward only, in a
//! few large writes per chunk. Memory: the open chunk (uncompressed and compressed, buffers
//! reused), its message index entries, and the summary's records (about 100 bytes per chunk).
//! The bytes depend only on the calls: compression runs on this thread, one frame per chunk.

use std::io::{self, Write};

use super::zstd_chunk::ChunkCompressor;

/// The first and last bytes of every MCAP file.
pub(super) const MAGIC: &[u8] = b"\x89MCAP0\r\n";

const OP_HEADER: u8 = 0x01;
const OP_FOOTER: u8 = 0x02;
const OP_SCHEMA: u8 = 0x03;
const OP_CHANNEL: u8 = 0x04;
const OP_MESSAGE: u8 = 0x05;
const OP_CHUNK: u8 = 0x06;
const OP_MESSAGE_INDEX: u8 = 0x07;
const OP_CHUNK_INDEX: u8 = 0x08;
const OP_STATISTICS: u8 = 0x0B;
const OP_SUMMARY_OFFSET: u8 = 0x0E;
const OP_DATA_END: u8 = 0x0F;

/// Bytes of a message record before its data: opcode, length, channel, sequence, two times.
const MESSAGE_HEAD: usize = 1 + 8 + 2 + 4 + 8 + 8;
/// Where a message record's publish time starts, right after its log time.
const PUBLISH_TIME_AT: usize = 1 + 8 + 2 + 4 + 8;

/// How chunks are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Chunks {
    /// Records as they are (compression `""`).
    Stored,
    /// One zstd frame per chunk, entropy-coded at this level (negative levels leave the literal
    /// bytes uncompressed).
    Zstd(i32),
}

/// An MCAP file being written to `W`.
pub(super) struct McapFile<W: Write> {
    out: W,
    /// Bytes written to `out` (the file offset of the next byte).
    written: u64,
    /// CRC of every byte written so far while in the data section.
    data_crc: crc32fast::Hasher,
    zstd: Option<ChunkCompressor>,
    /// The open chunk's records, uncompressed.
    chunk: Vec<u8>,
    /// The open chunk compressed (reused).
    packed: Vec<u8>,
    /// The smallest and largest log time of the open chunk's messages.
    chunk_times: Option<(u64, u64)>,
    /// Message index entries of the open chunk per channel (index = channel id - 1): log time and
    /// offset of the record in the chunk.
    chunk_messages: Vec<Vec<(u64, u64)>>,
    /// The last message record of each channel in the open chunk: its start and length.
    chunk_last: Vec<Option<(usize, usize)>>,
    /// Summary records, serialized as they will be written: schemas, channels, chunk indexes.
    schema_records: Vec<u8>,
    channel_records: Vec<u8>,
    chunk_index_records: Vec<u8>,
    /// Each schema's (name, encoding, data), to share one record between equal schemas.
    schemas: Vec<(String, String, Vec<u8>)>,
    /// Messages per channel (index = channel id - 1).
    channel_message_counts: Vec<u64>,
    message_times: Option<(u64, u64)>,
    chunk_count: u32,
    /// Scratch for one record at a time outside chunks.
    record: Vec<u8>,
}

/// Appends an MCAP string (u32 length, UTF-8 bytes).
fn put_str(out: &mut Vec<u8>, s: &str) {
    out.extend_from_slice(&(s.len() as u32).to_le_bytes());
    out.extend_from_slice(s.as_bytes());
}

/// Appends the opcode and a length placeholder; returns where the record's content starts.
fn open_record(out: &mut Vec<u8>, op: u8) -> usize {
    out.push(op);
    out.extend_from_slice(&[0; 8]);
    out.len()
}

/// Writes the length of the record whose content starts at `start` (see [`open_record`]).
fn close_record(out: &mut [u8], start: usize) {
    let len = (out.len() - start) as u64;
    out[start - 8..start].copy_from_slice(&len.to_le_bytes());
}

/// Appends a map of u16 keys to u64 values (u32 byte length, then the pairs).
fn put_u16_u64_map(out: &mut Vec<u8>, pairs: impl ExactSizeIterator<Item = (u16, u64)>) {
    out.extend_from_slice(&((pairs.len() * 10) as u32).to_le_bytes());
    for (k, v) in pairs {
        out.extend_from_slice(&k.to_le_bytes());
        out.extend_from_slice(&v.to_le_bytes());
    }
}

fn widen(times: Option<(u64, u64)>, t: u64) -> Option<(u64, u64)> {
    Some(times.map_or((t, t), |(a, b)| (a.min(t), b.max(t))))
}

impl<W: Write> McapFile<W> {
    /// Starts the file: magic and header record.
    pub(super) fn new(out: W, profile: &str, library: &str, chunks: Chunks) -> io::Result<Self> {
        let zstd = match chunks {
            Chunks::Stored => None,
            // One thread: the bytes must not depend on how many there are.
            Chunks::Zstd(level) => Some(ChunkCompressor::new(level)?),
        };
        let mut file = Self {
            out,
            written: 0,
            data_crc: crc32fast::Hasher::new(),
            zstd,
            chunk: Vec::new(),
            packed: Vec::new(),
            chunk_times: None,
            chunk_messages: Vec::new(),
            chunk_last: Vec::new(),
            schema_records: Vec::new(),
            channel_records: Vec::new(),
            chunk_index_records: Vec::new(),
            schemas: Vec::new(),
            channel_message_counts: Vec::new(),
            message_times: None,
            chunk_count: 0,
            record: Vec::new(),
        };
        let mut head = MAGIC.to_vec();
        let start = open_record(&mut head, OP_HEADER);
        put_str(&mut head, profile);
        put_str(&mut head, library);
        close_record(&mut head, start);
        file.write_data(&head)?;
        Ok(file)
    }

    /// Writes bytes of the data section (counted in its CRC).
    fn write_data(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.data_crc.update(bytes);
        self.out.write_all(bytes)?;
        self.written += bytes.len() as u64;
        Ok(())
    }

    /// Adds a schema (into the open chunk) and returns its id; a schema equal to an earlier one
    /// gets that one's id and no record.
    pub(super) fn add_schema(&mut self, name: &str, encoding: &str, data: &[u8]) -> u16 {
        if let Some(i) = self.schemas.iter().position(|s| s.0 == name && s.1 == encoding && s.2 == data) {
            return i as u16 + 1;
        }
        self.schemas.push((name.to_owned(), encoding.to_owned(), data.to_owned()));
        let id = self.schemas.len() as u16;
        let at = self.chunk.len();
        let start = open_record(&mut self.chunk, OP_SCHEMA);
        self.chunk.extend_from_slice(&id.to_le_bytes());
        put_str(&mut self.chunk, name);
        put_str(&mut self.chunk, encoding);
        self.chunk.extend_from_slice(&(data.len() as u32).to_le_bytes());
        self.chunk.extend_from_slice(data);
        close_record(&mut self.chunk, start);
        self.schema_records.extend_from_slice(&self.chunk[at..]);
        id
    }

    /// Adds a channel (into the open chunk) with its metadata (key, value pairs in key order)
    /// and returns its id.
    pub(super) fn add_channel(&mut self, schema: u16, topic: &str, encoding: &str, metadata: &[(&str, &str)]) -> u16 {
        self.channel_message_counts.push(0);
        self.chunk_messages.push(Vec::new());
        self.chunk_last.push(None);
        let id = self.channel_message_counts.len() as u16;
        let at = self.chunk.len();
        let start = open_record(&mut self.chunk, OP_CHANNEL);
        self.chunk.extend_from_slice(&id.to_le_bytes());
        self.chunk.extend_from_slice(&schema.to_le_bytes());
        put_str(&mut self.chunk, topic);
        put_str(&mut self.chunk, encoding);
        let bytes: usize = metadata.iter().map(|(k, v)| 8 + k.len() + v.len()).sum();
        self.chunk.extend_from_slice(&(bytes as u32).to_le_bytes());
        for (k, v) in metadata {
            put_str(&mut self.chunk, k);
            put_str(&mut self.chunk, v);
        }
        close_record(&mut self.chunk, start);
        self.channel_records.extend_from_slice(&self.chunk[at..]);
        id
    }

    /// Appends a message record of `channel` (an id from [`McapFile::add_channel`]) to the open
    /// chunk: its payload is `head` and then `fields` as little-endian 8-byte words (CDR: the
    /// encapsulation header, then fields that all are 8 bytes wide). `changed`, when the caller
    /// knows it, lists (ascending) the fields that differ from the channel's previous message; a
    /// changed field left out would corrupt the chunk (see [`ChunkCompressor::add_record`]).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn message(
        &mut self,
        channel: u16,
        sequence: u32,
        log_time: u64,
        publish_time: u64,
        head: &[u8],
        fields: &[u64],
        changed: Option<&[u32]>,
    ) {
        let at = self.chunk.len();
        let payload = head.len() + 8 * fields.len();
        let mut record = [0_u8; MESSAGE_HEAD];
        record[0] = OP_MESSAGE;
        record[1..9].copy_from_slice(&((MESSAGE_HEAD - 9 + payload) as u64).to_le_bytes());
        record[9..11].copy_from_slice(&channel.to_le_bytes());
        record[11..15].copy_from_slice(&sequence.to_le_bytes());
        record[15..23].copy_from_slice(&log_time.to_le_bytes());
        record[23..31].copy_from_slice(&publish_time.to_le_bytes());
        self.chunk.extend_from_slice(&record);
        self.chunk.extend_from_slice(head);
        let words = self.chunk.len();
        self.chunk.resize(words + 8 * fields.len(), 0);
        for (out, field) in self.chunk[words..].chunks_exact_mut(8).zip(fields) {
            out.copy_from_slice(&field.to_le_bytes());
        }
        let slot = usize::from(channel).wrapping_sub(1);
        if let Some(entries) = self.chunk_messages.get_mut(slot) {
            entries.push((log_time, at as u64));
            self.channel_message_counts[slot] += 1;
            if let Some(zstd) = &mut self.zstd {
                let len = self.chunk.len() - at;
                let previous = self.chunk_last[slot].filter(|&(_, l)| l == len).map(|(start, _)| start);
                zstd.add_record(&self.chunk, at, previous, MESSAGE_HEAD + head.len(), changed, Some(PUBLISH_TIME_AT));
                self.chunk_last[slot] = Some((at, len));
            }
        }
        self.chunk_times = widen(self.chunk_times, log_time);
        self.message_times = widen(self.message_times, log_time);
    }

    /// Ends the open chunk, if it holds any record: writes the chunk (checksummed, compressed)
    /// and its message indexes, and keeps its chunk index for the summary.
    pub(super) fn end_chunk(&mut self) -> io::Result<()> {
        if self.chunk.is_empty() {
            return Ok(());
        }
        let crc = crc32fast::hash(&self.chunk);
        let compression = match &mut self.zstd {
            Some(zstd) => {
                zstd.compress(&self.chunk, &mut self.packed)?;
                zstd.clear();
                "zstd"
            }
            None => "",
        };
        let stored: &[u8] = if self.zstd.is_some() { &self.packed } else { &self.chunk };
        let (start_time, end_time) = self.chunk_times.unwrap_or((0, 0));
        let chunk_start = self.written;
        let mut head = std::mem::take(&mut self.record);
        head.clear();
        let start = open_record(&mut head, OP_CHUNK);
        head.extend_from_slice(&start_time.to_le_bytes());
        head.extend_from_slice(&end_time.to_le_bytes());
        head.extend_from_slice(&(self.chunk.len() as u64).to_le_bytes());
        head.extend_from_slice(&crc.to_le_bytes());
        put_str(&mut head, compression);
        head.extend_from_slice(&(stored.len() as u64).to_le_bytes());
        let len = (head.len() - start + stored.len()) as u64;
        head[start - 8..start].copy_from_slice(&len.to_le_bytes());
        let head_len = head.len();
        // The chunk's head and its stored records, then its message indexes.
        self.data_crc.update(&head);
        self.data_crc.update(stored);
        self.out.write_all(&head)?;
        self.out.write_all(stored)?;
        self.written += (head_len + stored.len()) as u64;
        let chunk_length = self.written - chunk_start;
        let (uncompressed, compressed) = (self.chunk.len() as u64, stored.len() as u64);

        head.clear();
        let mut offsets: Vec<(u16, u64)> = Vec::new();
        for (slot, entries) in self.chunk_messages.iter_mut().enumerate().filter(|(_, e)| !e.is_empty()) {
            offsets.push((slot as u16 + 1, self.written + head.len() as u64));
            let start = open_record(&mut head, OP_MESSAGE_INDEX);
            head.extend_from_slice(&(slot as u16 + 1).to_le_bytes());
            head.extend_from_slice(&((entries.len() * 16) as u32).to_le_bytes());
            for (time, offset) in entries.drain(..) {
                head.extend_from_slice(&time.to_le_bytes());
                head.extend_from_slice(&offset.to_le_bytes());
            }
            close_record(&mut head, start);
        }
        let index_length = head.len() as u64;
        self.data_crc.update(&head);
        self.out.write_all(&head)?;
        self.written += index_length;
        self.record = head;

        let r = &mut self.chunk_index_records;
        let start = open_record(r, OP_CHUNK_INDEX);
        r.extend_from_slice(&start_time.to_le_bytes());
        r.extend_from_slice(&end_time.to_le_bytes());
        r.extend_from_slice(&chunk_start.to_le_bytes());
        r.extend_from_slice(&chunk_length.to_le_bytes());
        put_u16_u64_map(r, offsets.into_iter());
        r.extend_from_slice(&index_length.to_le_bytes());
        put_str(r, compression);
        r.extend_from_slice(&compressed.to_le_bytes());
        r.extend_from_slice(&uncompressed.to_le_bytes());
        close_record(r, start);

        self.chunk_count += 1;
        self.chunk.clear();
        self.chunk_last.fill(None);
        self.chunk_times = None;
        Ok(())
    }

    /// The output as it is, without finishing the file (a cut-short MCAP).
    pub(super) fn into_inner(self) -> W {
        self.out
    }

    /// Ends the open chunk and writes the data-end record, the summary, the footer and the
    /// magic; returns the output (flushed).
    pub(super) fn finish(mut self) -> io::Result<W> {
        self.end_chunk()?;
        let mut end = std::mem::take(&mut self.record);
        end.clear();
        let start = open_record(&mut end, OP_DATA_END);
        end.extend_from_slice(&self.data_crc.clone().finalize().to_le_bytes());
        close_record(&mut end, start);
        self.out.write_all(&end)?;
        self.written += end.len() as u64;

        // The summary: each group, then an offset record per group, then the footer.
        let summary_start = self.written;
        let mut summary = Vec::new();
        let mut groups = Vec::new();
        let mut group = |summary: &mut Vec<u8>, op: u8, records: &[u8]| {
            if !records.is_empty() {
                groups.push((op, summary_start + summary.len() as u64, records.len() as u64));
                summary.extend_from_slice(records);
            }
        };
        group(&mut summary, OP_SCHEMA, &self.schema_records);
        group(&mut summary, OP_CHANNEL, &self.channel_records);
        let mut stats = Vec::new();
        let start = open_record(&mut stats, OP_STATISTICS);
        let (first, last) = self.message_times.unwrap_or((0, 0));
        stats.extend_from_slice(&self.channel_message_counts.iter().sum::<u64>().to_le_bytes());
        stats.extend_from_slice(&(self.schemas.len() as u16).to_le_bytes());
        stats.extend_from_slice(&(self.channel_message_counts.len() as u32).to_le_bytes());
        stats.extend_from_slice(&0_u32.to_le_bytes()); // attachments
        stats.extend_from_slice(&0_u32.to_le_bytes()); // metadata records
        stats.extend_from_slice(&self.chunk_count.to_le_bytes());
        stats.extend_from_slice(&first.to_le_bytes());
        stats.extend_from_slice(&last.to_le_bytes());
        let counts = self.channel_message_counts.iter().enumerate().filter(|(_, n)| **n > 0);
        let counts: Vec<(u16, u64)> = counts.map(|(slot, n)| (slot as u16 + 1, *n)).collect();
        put_u16_u64_map(&mut stats, counts.into_iter());
        close_record(&mut stats, start);
        group(&mut summary, OP_STATISTICS, &stats);
        group(&mut summary, OP_CHUNK_INDEX, &self.chunk_index_records);
        let summary_offset_start = summary_start + summary.len() as u64;
        for (op, group_start, group_length) in groups {
            let start = open_record(&mut summary, OP_SUMMARY_OFFSET);
            summary.push(op);
            summary.extend_from_slice(&group_start.to_le_bytes());
            summary.extend_from_slice(&group_length.to_le_bytes());
            close_record(&mut summary, start);
        }
        // The summary CRC covers the summary and the footer up to the CRC itself.
        summary.push(OP_FOOTER);
        summary.extend_from_slice(&20_u64.to_le_bytes());
        summary.extend_from_slice(&summary_start.to_le_bytes());
        summary.extend_from_slice(&summary_offset_start.to_le_bytes());
        let crc = crc32fast::hash(&summary);
        summary.extend_from_slice(&crc.to_le_bytes());
        summary.extend_from_slice(MAGIC);
        self.out.write_all(&summary)?;
        self.out.flush()?;
        Ok(self.out)
    }
}
