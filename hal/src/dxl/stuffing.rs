//! Protocol 2.0 byte stuffing: on transmit, an `FD` is inserted after every `FF FF FD` in the
//! instruction .. parameter region so that the header `FF FF FD 00` never appears inside a
//! packet; on receive, the `FD` after each `FF FF FD` is removed again.
//!
//! Guarantees: `unstuff(stuff(x)) == x` for every `x`; neither function panics on any input.

/// Stuffing state, so a packet's body can be stuffed piece by piece without a copy.
#[derive(Default)]
pub struct Stuffer {
    /// How many bytes of `FF FF FD` have just been written.
    run: u8,
}

impl Stuffer {
    /// Appends `raw` to `out` with stuffing applied, continuing the pattern across calls.
    pub fn feed(&mut self, raw: &[u8], out: &mut Vec<u8>) {
        for &b in raw {
            out.push(b);
            self.run = match (self.run, b) {
                (0, 0xFF) | (1, 0xFF) => self.run + 1,
                (2, 0xFF) => 2,
                (2, 0xFD) => {
                    // The pattern is matched on the original bytes; the inserted FD breaks
                    // any overlap, exactly as the SDK's addStuffing does.
                    out.push(0xFD);
                    0
                }
                _ => 0,
            };
        }
    }
}

/// Appends `raw` to `out` with stuffing applied.
pub fn stuff_into(raw: &[u8], out: &mut Vec<u8>) {
    Stuffer::default().feed(raw, out);
}

/// Appends `stuffed` to `out` with the stuffing removed. A `FF FF FD` not followed by `FD`
/// (malformed input) is copied unchanged; the CRC has already been checked by then.
pub fn unstuff_into(stuffed: &[u8], out: &mut Vec<u8>) {
    let mut run = 0u8;
    let mut skip_next_fd = false;
    for &b in stuffed {
        if skip_next_fd {
            skip_next_fd = false;
            if b == 0xFD {
                continue;
            }
        }
        out.push(b);
        run = match (run, b) {
            (0, 0xFF) | (1, 0xFF) => run + 1,
            (2, 0xFF) => 2,
            (2, 0xFD) => {
                skip_next_fd = true;
                0
            }
            _ => 0,
        };
    }
}

/// Number of bytes `stuff_into` would add for `raw`.
pub fn stuffed_extra(raw: &[u8]) -> usize {
    let mut scratch = Vec::with_capacity(raw.len() + 4);
    stuff_into(raw, &mut scratch);
    scratch.len() - raw.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stuff(raw: &[u8]) -> Vec<u8> {
        let mut v = Vec::new();
        stuff_into(raw, &mut v);
        v
    }

    fn unstuff(s: &[u8]) -> Vec<u8> {
        let mut v = Vec::new();
        unstuff_into(s, &mut v);
        v
    }

    #[test]
    fn inserts_after_each_pattern() {
        assert_eq!(stuff(&[0xFF, 0xFF, 0xFD]), vec![0xFF, 0xFF, 0xFD, 0xFD]);
        assert_eq!(stuff(&[0xFF, 0xFF, 0xFF, 0xFD, 0x01]), vec![0xFF, 0xFF, 0xFF, 0xFD, 0xFD, 0x01]);
        assert_eq!(stuff(&[0xFF, 0xFD, 0xFF]), vec![0xFF, 0xFD, 0xFF]);
    }

    #[test]
    fn round_trips_a_tricky_sequence() {
        let raw = [0xFF, 0xFF, 0xFD, 0xFD, 0xFF, 0xFF, 0xFD, 0x00, 0xFF, 0xFF];
        assert_eq!(unstuff(&stuff(&raw)), raw.to_vec());
        assert_eq!(stuffed_extra(&raw), 2);
    }
}
