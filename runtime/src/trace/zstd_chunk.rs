//! zstd compression of an MCAP chunk whose matches the writer finds itself, as it appends each
//! message record, from what it knows of trace messages: a record repeats the channel's previous
//! record (one tick later) except for the values that changed, and a changed value often repeats
//! a value of the same record (an actuator and the target it follows, runs of NaN). zstd then
//! only entropy-codes those matches and the changed bytes (`ZSTD_compressSequences`).
//!
//! Why: zstd's own match finder, at its fastest level, spent most of the trace writer's time and
//! still missed half of those copies; on a match's trace these sequences compress 11 % smaller
//! than zstd level 1, and faster (docs/runtime.md, section 5).
//!
//! Guarantees: the output is one standard zstd frame of the chunk's bytes, which any zstd
//! decoder (Foxglove's, Python's, ours) reads; every match is checked against the bytes before it
//! is handed to zstd, zstd validates the sequences again (`ZSTD_c_validateSequences`), and if zstd
//! refuses them the chunk is compressed by zstd's own match finder instead. Deterministic: the
//! sequences depend only on the bytes, compression runs on this thread. No allocation per record
//! once the sequence buffer has grown to a chunk's size.
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::io;

use zstd::zstd_safe::zstd_sys as sys;

/// Shortest repeat of the previous record worth a sequence (shorter ones stay literal bytes):
/// zstd's shortest match.
const MIN_REPEAT: usize = 3;
/// Slots of the table of the current record's changed words (a power of two).
const WORD_SLOTS: usize = 1 << 10;

#[inline(always)]
fn word(bytes: &[u8], at: usize) -> u64 {
    let w: [u8; 8] = bytes[at..at + 8].try_into().unwrap_or([0; 8]);
    u64::from_le_bytes(w)
}

/// Whether the 32 bytes at `at` equal the 32 bytes at `from` (both in bounds).
#[inline(always)]
fn same_32(bytes: &[u8], at: usize, from: usize) -> bool {
    let (Some(a), Some(b)) = (bytes.get(at..at + 32), bytes.get(from..from + 32)) else { return false };
    // Four words xor-ed and or-ed: no call to memcmp for 32 bytes.
    (0..4).fold(0, |d, i| d | (word(a, 8 * i) ^ word(b, 8 * i))) == 0
}

fn zstd_error(code: usize) -> io::Error {
    // SAFETY: ZSTD_getErrorName returns a static NUL-terminated string for any code.
    let name = unsafe { std::ffi::CStr::from_ptr(sys::ZSTD_getErrorName(code)) };
    io::Error::other(format!("zstd: {}", name.to_string_lossy()))
}

/// An owned zstd compression context.
struct Context(std::ptr::NonNull<sys::ZSTD_CCtx>);

// SAFETY: a ZSTD_CCtx has no thread affinity; `Context` is used through `&mut` only.
unsafe impl Send for Context {}

impl Context {
    fn new() -> io::Result<Self> {
        // SAFETY: no preconditions; a null result means out of memory.
        let cctx = unsafe { sys::ZSTD_createCCtx() };
        std::ptr::NonNull::new(cctx).map(Self).ok_or_else(|| io::Error::other("zstd: out of memory"))
    }

    fn set(&mut self, param: sys::ZSTD_cParameter, value: i32) -> io::Result<()> {
        // SAFETY: the context is valid; zstd checks the parameter and its value.
        let code = unsafe { sys::ZSTD_CCtx_setParameter(self.0.as_ptr(), param, value) };
        // SAFETY: ZSTD_isError only inspects the code.
        if unsafe { sys::ZSTD_isError(code) } != 0 { Err(zstd_error(code)) } else { Ok(()) }
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: the context was made by ZSTD_createCCtx and is freed once.
        unsafe { sys::ZSTD_freeCCtx(self.0.as_ptr()) };
    }
}

/// Finds a chunk's sequences record by record and compresses the chunk with them.
pub(super) struct ChunkCompressor {
    level: i32,
    context: Context,
    sequences: Vec<sys::ZSTD_Sequence>,
    /// Where the literal bytes not yet covered by a sequence start.
    literals_from: usize,
    /// Where changed words of the current record were seen, by a hash of the word (positions
    /// in the chunk; stale slots are harmless, the bytes are checked).
    words: Box<[u32]>,
}

impl ChunkCompressor {
    /// A compressor at zstd level `level` (its entropy coding; negative levels leave literals
    /// uncompressed).
    pub(super) fn new(level: i32) -> io::Result<Self> {
        Ok(Self {
            level,
            context: Context::new()?,
            sequences: Vec::new(),
            literals_from: 0,
            words: vec![0; WORD_SLOTS].into_boxed_slice(),
        })
    }

    /// Starts a new chunk.
    pub(super) fn clear(&mut self) {
        self.sequences.clear();
        self.literals_from = 0;
    }

    /// A match of `len` bytes at `at`, copied from `distance` bytes before; the bytes since the
    /// last match are literals.
    fn repeat(&mut self, at: usize, len: usize, distance: usize) {
        // Lengths and distances fit: chunks are far below 4 GiB (`mcap_read::MAX_CHUNK_BYTES`).
        self.sequences.push(sys::ZSTD_Sequence {
            offset: distance as u32,
            litLength: (at - self.literals_from) as u32,
            matchLength: len as u32,
            rep: 0,
        });
        self.literals_from = at + len;
    }

    /// The bytes `[from, to)` repeat the record `distance` bytes before (0: none): a match if
    /// they are enough.
    fn repeat_run(&mut self, from: usize, to: usize, distance: usize) {
        if distance != 0 && to - from >= MIN_REPEAT {
            self.repeat(from, to - from, distance);
        }
    }

    /// An earlier position of the current record (at `start`) holding the word `w` found at
    /// `at`: the word before it, or a changed word seen in this record.
    fn copy_of(&mut self, chunk: &[u8], w: u64, at: usize, words_start: usize) -> Option<usize> {
        if at >= words_start + 8 && word(chunk, at - 8) == w {
            return Some(at - 8);
        }
        let slot = (w.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - WORD_SLOTS.trailing_zeros())) as usize;
        let pos = self.words[slot] as usize;
        // Chunks stay far below 4 GiB (`mcap_read::MAX_CHUNK_BYTES`).
        self.words[slot] = at as u32;
        // The bytes are checked, not the table: a stale slot can only miss a copy.
        (pos >= words_start && pos + 8 <= at && word(chunk, pos) == w).then_some(pos)
    }

    /// Finds the sequences of the record `chunk[start..]`, just appended. `previous` is where the
    /// same channel's previous record of this chunk starts, if it has the same length; bytes from
    /// `start + words_from` on are compared as 8-byte words (CDR fields, aligned after the
    /// encapsulation header). `changed`, when the caller knows it, lists (ascending) the words
    /// that differ from the previous record, so the others are not even read; a word listed that
    /// did not change costs nothing, a changed word left out would corrupt the chunk (debug
    /// builds check). `twin`, if given, is the offset (from `start`) of an 8-byte field of the
    /// head that often holds the same bytes as the 8 before it (MCAP's publish time, which nbh
    /// sets to the log time): copied from there, its changed bytes need not be literals.
    pub(super) fn add_record(
        &mut self,
        chunk: &[u8],
        start: usize,
        previous: Option<usize>,
        words_from: usize,
        changed: Option<&[u32]>,
        twin: Option<usize>,
    ) {
        let end = chunk.len();
        let distance = previous.map_or(0, |p| start - p);
        let repeats = |i: usize| distance != 0 && chunk[i] == chunk[i - distance];
        let words_start = (start + words_from).min(end);
        let words_end = words_start + (end - words_start) / 8 * 8;
        // The twin is copied when it fits in the head, equals the field before it and is not
        // simply the previous record's (a run of repeats is as cheap).
        let twin = twin.map(|t| start + t).filter(|&t| {
            t >= start + 8
                && t + 8 <= words_start
                && chunk[t - 8..t] == chunk[t..t + 8]
                && (distance == 0 || chunk[t..t + 8] != chunk[t - distance..t + 8 - distance])
        });
        // The run of bytes repeating the previous record since `run`.
        let mut run = start;
        let mut i = start;
        while i < words_start {
            if twin == Some(i) {
                self.repeat_run(run, i, distance);
                self.repeat(i, 8, 8);
                i += 8;
                run = i;
                continue;
            }
            if !repeats(i) {
                self.repeat_run(run, i, distance);
                run = i + 1;
            }
            i += 1;
        }
        let listed = changed.filter(|_| distance != 0);
        let mut next_listed = 0;
        let mut at = words_start;
        while at < words_end {
            // The next word that may differ from the previous record.
            match listed {
                Some(list) => {
                    // Words a copy already covered are passed over.
                    let rest = list.get(next_listed..).unwrap_or_default();
                    let Some(i) = rest.iter().position(|&w| words_start + 8 * w as usize >= at) else { break };
                    next_listed += i + 1;
                    at = words_start + 8 * rest[i] as usize;
                    if at >= words_end {
                        break;
                    }
                }
                None if distance != 0 => {
                    // Most of a record repeats the previous one: skip it 32 bytes at a time.
                    while at + 32 <= words_end && same_32(chunk, at, at - distance) {
                        at += 32;
                    }
                    if at >= words_end {
                        break;
                    }
                }
                None => {}
            }
            let w = word(chunk, at);
            let changed = if distance == 0 { u64::MAX } else { w ^ word(chunk, at - distance) };
            if changed == 0 {
                at += 8;
                continue;
            }
            if let Some(pos) = self.copy_of(chunk, w, at, words_start) {
                self.repeat_run(run, at, distance);
                let copy = at - pos;
                let mut to = at + 8;
                // Longer while the words go on repeating that copy and not the previous record.
                while to < words_end
                    && word(chunk, to) == word(chunk, to - copy)
                    && (distance == 0 || word(chunk, to) != word(chunk, to - distance))
                {
                    to += 8;
                }
                self.repeat(at, to - at, copy);
                run = to;
                at = to;
                continue;
            }
            // Little-endian: the lowest set byte of `changed` is the first byte that differs.
            let first = at + (changed.trailing_zeros() / 8) as usize;
            let last = at + 7 - (changed.leading_zeros() / 8) as usize;
            self.repeat_run(run, first, distance);
            run = last + 1;
            at += 8;
        }
        if let Some(list) = listed
            && cfg!(debug_assertions)
        {
            for w in (0..(words_end - words_start) / 8).filter(|w| list.binary_search(&(*w as u32)).is_err()) {
                let at = words_start + 8 * w;
                debug_assert_eq!(word(chunk, at), word(chunk, at - distance), "word {w} changed but is not listed");
            }
        }
        for i in words_end..end {
            if !repeats(i) {
                self.repeat_run(run, i, distance);
                run = i + 1;
            }
        }
        self.repeat_run(run, end, distance);
    }

    /// Compresses `chunk` (whose records were all added) into `out` as one zstd frame.
    pub(super) fn compress(&mut self, chunk: &[u8], out: &mut Vec<u8>) -> io::Result<()> {
        out.clear();
        let bound = zstd::compress_bound(chunk.len());
        out.reserve(bound);
        if self.sequences_are_valid(chunk.len())
            && let Ok(len) = self.compress_sequences(chunk, out, bound)
        {
            // SAFETY: zstd wrote `len` ≤ `bound` initialized bytes into `out`'s spare capacity.
            unsafe { out.set_len(len) };
            return Ok(());
        }
        // zstd refused the sequences (or they were wrong): its own match finder never fails.
        out.clear();
        zstd::bulk::Compressor::new(self.level)?.compress_to_buffer(chunk, out)?;
        Ok(())
    }

    /// Every sequence copies from bytes before it, at least 3 long, and none goes past the end.
    fn sequences_are_valid(&self, len: usize) -> bool {
        let mut at = 0_usize;
        self.sequences.iter().all(|s| {
            at += s.litLength as usize;
            let ok = s.matchLength >= 3 && s.offset >= 1 && s.offset as usize <= at;
            at += s.matchLength as usize;
            ok && at <= len
        })
    }

    fn compress_sequences(&mut self, chunk: &[u8], out: &mut Vec<u8>, bound: usize) -> io::Result<usize> {
        use sys::ZSTD_cParameter as P;
        // SAFETY: the context is valid; resetting between frames cannot fail.
        unsafe {
            sys::ZSTD_CCtx_reset(self.context.0.as_ptr(), sys::ZSTD_ResetDirective::ZSTD_reset_session_and_parameters)
        };
        self.context.set(P::ZSTD_c_compressionLevel, self.level)?;
        self.context.set(P::ZSTD_c_minMatch, 3)?;
        // A window over the whole chunk (the frame says its size, so decoders need no more).
        let window = usize::BITS - chunk.len().max(1 << 10).next_power_of_two().leading_zeros() - 1;
        self.context.set(P::ZSTD_c_windowLog, window.clamp(10, 27) as i32)?;
        // ZSTD_c_validateSequences.
        self.context.set(P::ZSTD_c_experimentalParam12, 1)?;
        // SAFETY: the context is valid; `out` has `bound` bytes of capacity; the sequences and the
        // chunk are valid for reads of their lengths; zstd validates the sequences against them.
        let code = unsafe {
            sys::ZSTD_compressSequences(
                self.context.0.as_ptr(),
                out.as_mut_ptr().cast(),
                bound,
                self.sequences.as_ptr(),
                self.sequences.len(),
                chunk.as_ptr().cast(),
                chunk.len(),
            )
        };
        // SAFETY: ZSTD_isError only inspects the code.
        if unsafe { sys::ZSTD_isError(code) } != 0 { Err(zstd_error(code)) } else { Ok(code) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Records of a 3-byte head and `len` bytes of words, each the previous one with its head's
    /// second byte and two words changed: one to a new value, the next but one to a copy of it
    /// (as an actuator follows its target).
    fn records(n: usize, len: usize) -> (Vec<u8>, Vec<usize>) {
        let mut chunk = Vec::new();
        let mut starts = Vec::new();
        let mut values: Vec<u64> = (0..len as u64 / 8).map(|i| i * 0x0101_0101).collect();
        for r in 0..n {
            let a = (r * 7) % (values.len() - 2);
            values[a] = (r as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
            values[a + 2] = values[a];
            starts.push(chunk.len());
            chunk.extend_from_slice(&[0x05, r as u8, 0xff]);
            values.iter().for_each(|v| chunk.extend_from_slice(&v.to_le_bytes()));
        }
        (chunk, starts)
    }

    #[test]
    fn repeats_and_copies_become_matches_and_chunks_decompress_exactly() {
        let (chunk, starts) = records(300, 800);
        let mut z = ChunkCompressor::new(1).unwrap();
        for (i, &s) in starts.iter().enumerate() {
            z.add_record(&chunk[..s + 3 + 800], s, i.checked_sub(1).map(|p| starts[p]), 3, None, None);
        }
        assert!(z.sequences_are_valid(chunk.len()));
        // Literal bytes left: the first record, and per later record about its head's first two
        // bytes (a repeat of one byte is too short) and its new word; the copy is a match.
        let matched: usize = z.sequences.iter().map(|s| s.matchLength as usize).sum();
        assert!(chunk.len() - matched <= 803 + 299 * 11, "{} literal bytes", chunk.len() - matched);
        let copies = z.sequences.iter().filter(|s| s.offset < 803).count();
        assert!(copies >= 290, "{copies} copies within a record");
        let mut out = Vec::new();
        z.compress(&chunk, &mut out).unwrap();
        assert_eq!(zstd::bulk::decompress(&out, chunk.len()).unwrap(), chunk);
        assert!(out.len() < chunk.len() / 10, "{} bytes", out.len());
        // A second chunk reuses the compressor.
        z.clear();
        z.add_record(&chunk[..803], 0, None, 3, None, None);
        z.compress(&chunk[..803], &mut out).unwrap();
        assert_eq!(zstd::bulk::decompress(&out, 803).unwrap(), &chunk[..803]);
    }

    #[test]
    fn listing_the_changed_words_finds_what_scanning_finds() {
        let (chunk, starts) = records(50, 80);
        let (mut scan, mut listed) = (ChunkCompressor::new(1).unwrap(), ChunkCompressor::new(1).unwrap());
        for (i, &s) in starts.iter().enumerate() {
            let record = &chunk[..s + 83];
            let previous = i.checked_sub(1).map(|p| starts[p]);
            scan.add_record(record, s, previous, 3, None, None);
            // The words that differ, plus one that does not (listing too much is harmless).
            let mut changed: Vec<u32> = (0..10)
                .filter(|&w| previous.is_none_or(|p| record[s + 3 + 8 * w..][..8] != chunk[p + 3 + 8 * w..][..8]))
                .map(|w| w as u32)
                .collect();
            if !changed.contains(&9) {
                changed.push(9);
            }
            listed.add_record(record, s, previous, 3, Some(&changed), None);
        }
        let triples = |z: &ChunkCompressor| -> Vec<(u32, u32, u32)> {
            z.sequences.iter().map(|s| (s.offset, s.litLength, s.matchLength)).collect()
        };
        assert_eq!(triples(&scan), triples(&listed));
        assert!(scan.sequences.len() > 50);
    }

    #[test]
    fn a_head_field_that_repeats_the_one_before_it_is_copied_from_there() {
        // Records of a 20-byte head (4 fixed bytes, then a time twice, as MCAP's log and publish
        // times) and 4 unchanging words; the time changes in three bytes per record.
        let mut chunk = Vec::new();
        let mut starts = Vec::new();
        for r in 0..100_u64 {
            starts.push(chunk.len());
            chunk.extend_from_slice(&[1, 2, 3, 4]);
            let time = (r * 12_000_000).to_le_bytes();
            chunk.extend_from_slice(&time);
            chunk.extend_from_slice(&time);
            (0..4_u64).for_each(|w| chunk.extend_from_slice(&w.to_le_bytes()));
        }
        let literals = |twin: Option<usize>| {
            let mut z = ChunkCompressor::new(1).unwrap();
            for (i, &s) in starts.iter().enumerate() {
                z.add_record(&chunk[..s + 52], s, i.checked_sub(1).map(|p| starts[p]), 20, None, twin);
            }
            assert!(z.sequences_are_valid(chunk.len()));
            let mut out = Vec::new();
            z.compress(&chunk, &mut out).unwrap();
            assert_eq!(zstd::bulk::decompress(&out, chunk.len()).unwrap(), chunk);
            chunk.len() - z.sequences.iter().map(|s| s.matchLength as usize).sum::<usize>()
        };
        // The first record is literal; then without the twin each record's time is literal
        // twice, with it once (its second copy is a match of 8 bytes at distance 8).
        let (without, with) = (literals(None), literals(Some(12)));
        assert!(with + 99 * 2 <= without, "{with} literal bytes with the twin, {without} without");
        // A twin that does not equal the field before it is not copied: still exact.
        assert_eq!(literals(Some(8)), without);
    }

    #[test]
    fn invalid_sequences_fall_back_to_zstd_alone() {
        let (chunk, _) = records(10, 64);
        let mut z = ChunkCompressor::new(1).unwrap();
        // A match reaching before the chunk: refused before zstd sees it.
        z.repeat(4, 8, 100);
        assert!(!z.sequences_are_valid(chunk.len()));
        let mut out = Vec::new();
        z.compress(&chunk, &mut out).unwrap();
        assert_eq!(zstd::bulk::decompress(&out, chunk.len()).unwrap(), chunk);
    }
}
