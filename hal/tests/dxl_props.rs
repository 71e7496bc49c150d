//! Property tests of the codecs: encode → decode round trips, stuffing round trips, and no
//! panic (and eventual resynchronisation) on arbitrary bytes.

use nbh_hal::dxl::stuffing::{stuff_into, unstuff_into};
use nbh_hal::dxl::{DecodeEvent, Decoder, Instruction, Protocol, Status, protocol1, protocol2};
use proptest::prelude::*;

fn protocol() -> impl Strategy<Value = Protocol> {
    prop_oneof![Just(Protocol::V1), Just(Protocol::V2)]
}

/// Collects every frame `decoder` can get out of what it holds, abandoning partial frames at
/// the end as the bus master does when the wire goes quiet.
fn drain(decoder: &mut Decoder) -> Vec<(u8, u8, Vec<u8>)> {
    let mut frames = Vec::new();
    loop {
        while let Some(event) = decoder.next_event() {
            if let DecodeEvent::Frame(f) = event {
                frames.push((f.id, f.code, f.params.to_vec()));
            }
        }
        if decoder.pending() == 0 {
            return frames;
        }
        decoder.abandon_partial();
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn write_round_trips(p in protocol(), id in 0u8..=252, addr in 0u16..=255, data in proptest::collection::vec(any::<u8>(), 1..120)) {
        let instruction = Instruction::Write { addr, data: &data };
        let mut bytes = Vec::new();
        instruction.encode(p, id, &mut bytes).expect("encodes");
        let mut decoder = Decoder::new(p);
        decoder.push(&bytes);
        let Some(DecodeEvent::Frame(frame)) = decoder.next_event() else { panic!("no frame") };
        prop_assert_eq!(frame.id, id);
        prop_assert_eq!(Instruction::parse(p, &frame).expect("parses"), instruction);
    }

    #[test]
    fn group_instructions_round_trip(p in protocol(), addr in 0u16..=255, len in 1u16..=8, n in 1usize..=20, seed in any::<u8>()) {
        let data: Vec<u8> = (0..n).flat_map(|i| {
            let mut entry = vec![i as u8 + 1];
            entry.extend((0..len).map(|k| seed.wrapping_mul(k as u8 + 3).wrapping_add(i as u8)));
            entry
        }).collect();
        let sync = Instruction::SyncWrite { addr, len, data: &data };
        let mut bytes = Vec::new();
        sync.encode(p, 0xFE, &mut bytes).expect("encodes");
        let mut decoder = Decoder::new(p);
        decoder.push(&bytes);
        let Some(DecodeEvent::Frame(frame)) = decoder.next_event() else { panic!("no frame") };
        prop_assert_eq!(Instruction::parse(p, &frame).expect("parses"), sync);
    }

    #[test]
    fn status_round_trips(p in protocol(), id in 0u8..=252, error in 0u8..=0x7F, data in proptest::collection::vec(any::<u8>(), 0..200)) {
        let mut bytes = Vec::new();
        match p {
            Protocol::V1 => protocol1::encode_status(id, error, &data, &mut bytes),
            Protocol::V2 => protocol2::encode_status(id, error, &data, &mut bytes),
        }.expect("encodes");
        let mut decoder = Decoder::new(p);
        decoder.push(&bytes);
        let Some(DecodeEvent::Frame(frame)) = decoder.next_event() else { panic!("no frame") };
        let status = Status::parse(p, &frame).expect("status");
        prop_assert_eq!((status.id, status.error.raw(), status.data), (id, error, data.as_slice()));
    }

    #[test]
    fn stuffing_round_trips(raw in proptest::collection::vec(prop_oneof![Just(0xFFu8), Just(0xFD), Just(0x00), any::<u8>()], 0..300)) {
        let mut stuffed = Vec::new();
        stuff_into(&raw, &mut stuffed);
        // After stuffing, FF FF FD is always followed by the inserted FD.
        for i in 0..stuffed.len().saturating_sub(2) {
            if stuffed[i..i + 3] == [0xFF, 0xFF, 0xFD] {
                prop_assert_eq!(stuffed.get(i + 3), Some(&0xFD));
            }
        }
        let mut back = Vec::new();
        unstuff_into(&stuffed, &mut back);
        prop_assert_eq!(back, raw);
    }

    #[test]
    fn arbitrary_bytes_never_panic(
        p in protocol(),
        noise in proptest::collection::vec(prop_oneof![Just(0xFFu8), Just(0xFD), Just(0x00), any::<u8>()], 0..1000),
        chunk in 1usize..64,
    ) {
        let mut decoder = Decoder::new(p);
        let mut frame_bytes = 0usize;
        for piece in noise.chunks(chunk) {
            decoder.push(piece);
            while let Some(event) = decoder.next_event() {
                if let DecodeEvent::Frame(f) = event {
                    frame_bytes += f.params.len();
                }
            }
        }
        frame_bytes += drain(&mut decoder).iter().map(|(_, _, params)| params.len()).sum::<usize>();
        prop_assert_eq!(decoder.pending(), 0);
        prop_assert!(decoder.stats().dropped_bytes as usize + frame_bytes <= noise.len());
    }

    #[test]
    fn a_good_packet_after_noise_is_found_and_the_noise_counted(
        p in protocol(),
        noise in proptest::collection::vec(0u8..0xFF, 0..600),
        chunk in 1usize..64,
    ) {
        // Noise without 0xFF cannot contain a header, so the decoder must drop exactly it.
        let mut good = Vec::new();
        match p {
            Protocol::V1 => protocol1::encode_status(7, 0, &[1, 2, 3], &mut good),
            Protocol::V2 => protocol2::encode_status(7, 0, &[1, 2, 3], &mut good),
        }.expect("encodes");
        let mut bytes = noise.clone();
        bytes.extend_from_slice(&good);
        let mut decoder = Decoder::new(p);
        let mut frames = Vec::new();
        for piece in bytes.chunks(chunk) {
            decoder.push(piece);
            while let Some(event) = decoder.next_event() {
                if let DecodeEvent::Frame(f) = event {
                    frames.push((f.id, f.code, f.params.to_vec()));
                }
            }
        }
        let code = if p == Protocol::V1 { 0 } else { 0x55 };
        let want_params = if p == Protocol::V1 { vec![1, 2, 3] } else { vec![0, 1, 2, 3] };
        prop_assert_eq!(frames, vec![(7, code, want_params)]);
        prop_assert_eq!(decoder.stats().dropped_bytes as usize, noise.len());
    }

    #[test]
    fn instruction_parse_never_panics(p in protocol(), code in any::<u8>(), params in proptest::collection::vec(any::<u8>(), 0..64)) {
        let frame = nbh_hal::dxl::Frame { id: 1, code, params: &params };
        let _ = Instruction::parse(p, &frame);
        let _ = Status::parse(p, &frame);
    }
}
