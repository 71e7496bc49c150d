//! Fault injection for the emulator: dropped replies, corrupted bytes on the wire at a given
//! rate, servos (or the sensor board) that go silent, hardware error bits raised, a sensor board
//! whose samples stop; plus the seeded generator that
//! makes every faulty run reproducible.
//!
//! Guarantees: the same seed and the same traffic give the same faults; [`FaultConfig::parse`]
//! rejects anything it does not understand with a message naming the item and the fix.

use std::collections::BTreeMap;

use crate::dxl::packet::P1Error;

/// What goes wrong, and how often.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FaultConfig {
    /// Probability that a servo's reply is not sent at all.
    pub drop_reply_rate: f64,
    /// Probability that any byte on the wire (either direction) is corrupted.
    pub corrupt_byte_rate: f64,
    /// Servos that never answer (as if unplugged from the bus).
    pub silent: Vec<u8>,
    /// Error bits (P1 ERR layout: 0x01 voltage, 0x04 overheating, 0x20 overload) raised
    /// permanently on a servo; X-series servos report them via Hardware Error Status.
    pub error_bits: BTreeMap<u8, u8>,
    /// Sensor boards whose sampling has stopped: they answer, with the same sample each time.
    #[serde(default)]
    pub stale: Vec<u8>,
    /// Seed of the fault generator.
    pub seed: u64,
}

impl FaultConfig {
    /// True when nothing is injected.
    pub fn is_none(&self) -> bool {
        self.drop_reply_rate == 0.0
            && self.corrupt_byte_rate == 0.0
            && self.silent.is_empty()
            && self.error_bits.is_empty()
            && self.stale.is_empty()
    }

    /// Parses the CLI form: comma-separated items
    /// `drop=RATE`, `corrupt=RATE`, `silent=ID[+ID…]`, `error=ID:KIND[+KIND…]` (KIND is
    /// `voltage`, `overheating`, `overload`, `angle`), `stale=ID` (a sensor board whose samples
    /// stop), `seed=N`. Rates are in [0, 1] or a
    /// percentage (`1%`).
    pub fn parse(spec: &str) -> Result<FaultConfig, String> {
        let mut config = FaultConfig { seed: 1, ..FaultConfig::default() };
        for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (key, value) = item
                .split_once('=')
                .ok_or_else(|| format!("fault `{item}` has no `=`: write e.g. `corrupt=0.01` or `silent=3`"))?;
            match key.trim() {
                "drop" => config.drop_reply_rate = parse_rate(item, value)?,
                "corrupt" => config.corrupt_byte_rate = parse_rate(item, value)?,
                "silent" => {
                    for id in value.split('+') {
                        config.silent.push(parse_id(item, id)?);
                    }
                }
                "stale" => {
                    for id in value.split('+') {
                        config.stale.push(parse_id(item, id)?);
                    }
                }
                "error" => {
                    let (id, kinds) = value
                        .split_once(':')
                        .ok_or_else(|| format!("fault `{item}`: write `error=ID:KIND`, e.g. `error=5:overheating`"))?;
                    let id = parse_id(item, id)?;
                    let mut bits = 0u8;
                    for kind in kinds.split('+') {
                        bits |= match kind.trim() {
                            "voltage" => P1Error::INPUT_VOLTAGE,
                            "overheating" | "overheat" => P1Error::OVERHEATING,
                            "overload" => P1Error::OVERLOAD,
                            "angle" => P1Error::ANGLE_LIMIT,
                            other => {
                                return Err(format!(
                                    "fault `{item}`: unknown error kind `{other}`: use voltage, overheating, overload or angle"
                                ));
                            }
                        };
                    }
                    *config.error_bits.entry(id).or_default() |= bits;
                }
                "seed" => {
                    config.seed =
                        value.trim().parse().map_err(|_| format!("fault `{item}`: the seed must be a whole number"))?
                }
                other => {
                    return Err(format!(
                        "unknown fault `{other}` in `{item}`: use drop=RATE, corrupt=RATE, silent=ID, error=ID:KIND, stale=ID or seed=N"
                    ));
                }
            }
        }
        Ok(config)
    }
}

fn parse_rate(item: &str, value: &str) -> Result<f64, String> {
    let value = value.trim();
    let (number, scale) = match value.strip_suffix('%') {
        Some(n) => (n, 0.01),
        None => (value, 1.0),
    };
    let rate =
        number.trim().parse::<f64>().ok().map(|r| r * scale).filter(|r| (0.0..=1.0).contains(r)).ok_or_else(|| {
            format!("fault `{item}`: the rate must be a number from 0 to 1 (or a percentage like 1%)")
        })?;
    Ok(rate)
}

fn parse_id(item: &str, value: &str) -> Result<u8, String> {
    value
        .trim()
        .parse::<u8>()
        .ok()
        .filter(|id| *id <= 253)
        .ok_or_else(|| format!("fault `{item}`: `{}` is not a servo ID (0–253)", value.trim()))
}

/// SplitMix64: small, fast, seedable, and identical on every platform.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        p > 0.0 && self.next_f64() < p
    }
}

/// Corrupts bytes of `bytes` in place at `rate` (each hit XORs a non-zero mask); returns how
/// many were corrupted.
pub fn corrupt(bytes: &mut [u8], rate: f64, rng: &mut Rng) -> usize {
    if rate <= 0.0 {
        return 0;
    }
    let mut hits = 0;
    for b in bytes.iter_mut() {
        if rng.chance(rate) {
            *b ^= (rng.next_u64() % 255 + 1) as u8;
            hits += 1;
        }
    }
    hits
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_cli_form() {
        let f = FaultConfig::parse("corrupt=1%,silent=3+4,error=5:overheating+overload,drop=0.1,stale=200,seed=9")
            .expect("parse");
        assert_eq!(f.corrupt_byte_rate, 0.01);
        assert_eq!(f.drop_reply_rate, 0.1);
        assert_eq!(f.silent, vec![3, 4]);
        assert_eq!(f.error_bits.get(&5), Some(&(P1Error::OVERHEATING | P1Error::OVERLOAD)));
        assert_eq!(f.seed, 9);
        assert_eq!(f.stale, vec![200]);
    }

    #[test]
    fn rejects_nonsense_with_a_hint() {
        for bad in ["corrupt=2", "silent=x", "error=5", "error=5:fire", "bogus=1", "drop"] {
            let err = FaultConfig::parse(bad).expect_err(bad);
            assert!(err.contains(bad.split('=').next().unwrap_or(bad)), "{bad}: {err}");
        }
    }

    #[test]
    fn corruption_rate_is_about_right_and_reproducible() {
        let mut a = vec![0u8; 100_000];
        let hits = corrupt(&mut a, 0.01, &mut Rng::new(7));
        assert!((800..1200).contains(&hits), "{hits}");
        let mut b = vec![0u8; 100_000];
        corrupt(&mut b, 0.01, &mut Rng::new(7));
        assert_eq!(a, b);
        assert_eq!(a.iter().filter(|&&x| x != 0).count(), hits);
    }
}
