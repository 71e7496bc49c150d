//! The codecs against published packets (docs/dxl.md, "Packet test vectors"), both directions:
//! typed packet → bytes, and bytes → decoder → typed packet.

use nbh_hal::dxl::crc::crc16_p2;
use nbh_hal::dxl::packet::{BulkReadEntry, P1Error, bulk_read_entries, push_bulk_read, sync_write_entries};
use nbh_hal::dxl::{DecodeEvent, Decoder, Instruction, Protocol, Status, protocol1, protocol2};

fn hex(text: &str) -> Vec<u8> {
    text.split_whitespace().map(|b| u8::from_str_radix(b, 16).expect("hex")).collect()
}

fn encode(protocol: Protocol, id: u8, instruction: Instruction<'_>) -> Vec<u8> {
    let mut out = Vec::new();
    instruction.encode(protocol, id, &mut out).expect("encodes");
    out
}

fn encode_status(protocol: Protocol, id: u8, error: u8, data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    match protocol {
        Protocol::V1 => protocol1::encode_status(id, error, data, &mut out),
        Protocol::V2 => protocol2::encode_status(id, error, data, &mut out),
    }
    .expect("encodes");
    out
}

/// Decodes exactly one frame from `bytes` and checks it is an instruction equal to `want`.
fn decodes_to(protocol: Protocol, bytes: &[u8], id: u8, want: Instruction<'_>) {
    let mut decoder = Decoder::new(protocol);
    decoder.push(bytes);
    match decoder.next_event() {
        Some(DecodeEvent::Frame(frame)) => {
            assert_eq!(frame.id, id);
            assert_eq!(Instruction::parse(protocol, &frame).expect("parses"), want);
        }
        other => panic!("expected a frame from {bytes:02X?}, got {other:?}"),
    }
    assert!(decoder.next_event().is_none());
    assert_eq!(decoder.stats().dropped_bytes, 0);
}

/// Checks a status vector both ways.
fn status_vector(protocol: Protocol, text: &str, id: u8, error: u8, data: &[u8]) {
    let bytes = hex(text);
    assert_eq!(encode_status(protocol, id, error, data), bytes, "encode {text}");
    let mut decoder = Decoder::new(protocol);
    decoder.push(&bytes);
    let Some(DecodeEvent::Frame(frame)) = decoder.next_event() else { panic!("no frame in {text}") };
    let status = Status::parse(protocol, &frame).expect("status");
    assert_eq!((status.id, status.error.raw(), status.data), (id, error, data), "decode {text}");
}

fn instruction_vector(protocol: Protocol, text: &str, id: u8, instruction: Instruction<'_>) {
    let bytes = hex(text);
    assert_eq!(encode(protocol, id, instruction), bytes, "encode {text}");
    decodes_to(protocol, &bytes, id, instruction);
}

const P1: Protocol = Protocol::V1;
const P2: Protocol = Protocol::V2;

#[test]
fn p1_emanual_vectors() {
    instruction_vector(P1, "FF FF 01 05 03 0C 64 AA DC", 1, Instruction::Write { addr: 0x0C, data: &[0x64, 0xAA] });
    instruction_vector(P1, "FF FF 01 02 01 FB", 1, Instruction::Ping);
    status_vector(P1, "FF FF 01 02 00 FC", 1, 0, &[]);
    instruction_vector(P1, "FF FF 01 04 02 2B 01 CC", 1, Instruction::Read { addr: 43, len: 1 });
    status_vector(P1, "FF FF 01 03 00 20 DB", 1, 0, &[0x20]);
    instruction_vector(P1, "FF FF FE 04 03 03 01 F6", 0xFE, Instruction::Write { addr: 3, data: &[1] });
    instruction_vector(P1, "FF FF 01 05 04 1E F4 01 E2", 1, Instruction::RegWrite { addr: 30, data: &[0xF4, 0x01] });
    instruction_vector(P1, "FF FF FE 02 05 FA", 0xFE, Instruction::Action);
    instruction_vector(P1, "FF FF 00 02 06 F7", 0, Instruction::FactoryReset { mode: 0xFF });
    status_vector(P1, "FF FF 00 02 00 FD", 0, 0, &[]);
    let sync = hex("00 10 00 50 01 01 20 02 60 03");
    instruction_vector(
        P1,
        "FF FF FE 0E 83 1E 04 00 10 00 50 01 01 20 02 60 03 67",
        0xFE,
        Instruction::SyncWrite { addr: 0x1E, len: 4, data: &sync },
    );
    let entries: Vec<_> = sync_write_entries(4, &sync).collect();
    assert_eq!(entries, vec![(0, &sync[1..5]), (1, &sync[6..10])]);
    let mut bulk = Vec::new();
    push_bulk_read(P1, &mut bulk, BulkReadEntry { id: 1, addr: 30, len: 2 });
    push_bulk_read(P1, &mut bulk, BulkReadEntry { id: 2, addr: 36, len: 2 });
    instruction_vector(P1, "FF FF FE 09 92 00 02 01 1E 02 02 24 1D", 0xFE, Instruction::BulkRead { params: &bulk });
    assert_eq!(bulk_read_entries(P1, &bulk).map(|e| e.id).collect::<Vec<_>>(), vec![1, 2]);
    status_vector(P1, "FF FF 01 04 00 00 80 7A", 1, 0, &[0x00, 0x80]);
    status_vector(P1, "FF FF 02 04 00 00 80 79", 2, 0, &[0x00, 0x80]);
    status_vector(P1, "FF FF 01 02 24 D8", 1, P1Error::OVERLOAD | P1Error::OVERHEATING, &[]);
}

#[test]
fn p1_error_bits_decode_by_name() {
    let names: Vec<_> = P1Error(0x24).names().collect();
    assert_eq!(names, vec!["overheating", "overload"]);
}

#[test]
fn p1_sdk_vectors() {
    instruction_vector(P1, "FF FF 01 04 03 18 01 DE", 1, Instruction::Write { addr: 24, data: &[1] });
    instruction_vector(P1, "FF FF 01 04 02 24 08 CC", 1, Instruction::Read { addr: 36, len: 8 });
    status_vector(P1, "FF FF 01 0A 00 00 02 00 00 00 00 94 28 36", 1, 0, &hex("00 02 00 00 00 00 94 28"));
    let data = hex("01 01 01 20 20 00 02 02 01 01 20 20 FF 01 03 01 01 20 20 FF 03");
    instruction_vector(
        P1,
        "FF FF FE 19 83 1A 06 01 01 01 20 20 00 02 02 01 01 20 20 FF 01 03 01 01 20 20 FF 03 75",
        0xFE,
        Instruction::SyncWrite { addr: 0x1A, len: 6, data: &data },
    );
    let mut data = Vec::new();
    let mut text = String::from("FF FF FE 40 83 1E 02");
    for id in 1..=20u8 {
        data.extend_from_slice(&[id, 0x00, 0x02]);
        text.push_str(&format!(" {id:02X} 00 02"));
    }
    text.push_str(" 24");
    let bytes = encode(P1, 0xFE, Instruction::SyncWrite { addr: 30, len: 2, data: &data });
    assert_eq!(bytes.len(), 68);
    instruction_vector(P1, &text, 0xFE, Instruction::SyncWrite { addr: 30, len: 2, data: &data });
}

#[test]
fn p2_crc_catalogue() {
    assert_eq!(crc16_p2(b"123456789"), 0xFEE8);
}

#[test]
fn p2_emanual_vectors() {
    instruction_vector(P2, "FF FF FD 00 01 03 00 01 19 4E", 1, Instruction::Ping);
    status_vector(P2, "FF FF FD 00 01 07 00 55 00 06 04 26 65 5D", 1, 0, &[0x06, 0x04, 0x26]);
    instruction_vector(P2, "FF FF FD 00 FE 03 00 01 31 42", 0xFE, Instruction::Ping);
    instruction_vector(P2, "FF FF FD 00 01 07 00 02 84 00 04 00 1D 15", 1, Instruction::Read { addr: 132, len: 4 });
    status_vector(P2, "FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0", 1, 0, &[0xA6, 0, 0, 0]);
    instruction_vector(
        P2,
        "FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89",
        1,
        Instruction::Write { addr: 116, data: &[0x00, 0x02, 0x00, 0x00] },
    );
    status_vector(P2, "FF FF FD 00 01 04 00 55 00 A1 0C", 1, 0, &[]);
    let data = hex("01 96 00 00 00 02 AA 00 00 00");
    instruction_vector(
        P2,
        "FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87",
        0xFE,
        Instruction::SyncWrite { addr: 116, len: 4, data: &data },
    );
    instruction_vector(
        P2,
        "FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA",
        0xFE,
        Instruction::SyncRead { addr: 132, len: 4, ids: &[1, 2] },
    );
    status_vector(P2, "FF FF FD 00 02 08 00 55 00 1F 08 00 00 BA BE", 2, 0, &[0x1F, 0x08, 0, 0]);
    let mut bulk = Vec::new();
    push_bulk_read(P2, &mut bulk, BulkReadEntry { id: 1, addr: 144, len: 2 });
    push_bulk_read(P2, &mut bulk, BulkReadEntry { id: 2, addr: 146, len: 1 });
    instruction_vector(
        P2,
        "FF FF FD 00 FE 0D 00 92 01 90 00 02 00 02 92 00 01 00 1A 05",
        0xFE,
        Instruction::BulkRead { params: &bulk },
    );
    status_vector(P2, "FF FF FD 00 01 06 00 55 00 77 00 C3 69", 1, 0, &[0x77, 0x00]);
    status_vector(P2, "FF FF FD 00 02 05 00 55 00 24 8B A9", 2, 0, &[0x24]);
}

#[test]
fn p2_stuffing_vector() {
    instruction_vector(
        P2,
        "FF FF FD 00 01 0A 00 03 74 00 00 FF FF FD FD 2F CD",
        1,
        Instruction::Write { addr: 116, data: &[0x00, 0xFF, 0xFF, 0xFD] },
    );
}

#[test]
fn instructions_outside_protocol_1_are_refused() {
    let mut out = Vec::new();
    for instruction in [Instruction::Reboot, Instruction::SyncRead { addr: 0, len: 1, ids: &[1] }] {
        assert!(instruction.encode(P1, 1, &mut out).is_err(), "{}", instruction.name());
    }
    assert!(Instruction::Read { addr: 300, len: 1 }.encode(P1, 1, &mut out).is_err());
    assert!(Instruction::Write { addr: 0, data: &[0; 300] }.encode(P1, 1, &mut out).is_err());
    assert!(out.is_empty());
}

#[test]
fn decoder_resynchronises_after_noise_and_bad_checksums() {
    let mut bytes = hex("00 FF 13 FF FF 01 02 00 FD"); // noise, then a P1 status with a bad checksum
    bytes.extend(hex("FF FF 01 02 00 FC"));
    let mut decoder = Decoder::new(P1);
    for chunk in bytes.chunks(2) {
        decoder.push(chunk);
    }
    assert_eq!(decoder.next_event(), Some(DecodeEvent::BadChecksum { id: 1 }));
    assert!(matches!(decoder.next_event(), Some(DecodeEvent::Frame(f)) if f.id == 1 && f.params.is_empty()));
    assert_eq!(decoder.next_event(), None);
    let stats = decoder.stats();
    assert_eq!((stats.frames, stats.checksum_errors), (1, 1));
    assert_eq!(stats.dropped_bytes, 9);
}
