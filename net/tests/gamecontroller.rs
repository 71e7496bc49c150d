//! The GameController wire format: sizes and offsets of the reference, round trips, and a
//! decoder that never panics on bad bytes.

use nbh_net::gamecontroller::packet::{PACKET_SIZE, PLAYERS, STATUS_SIZE};
use nbh_net::gamecontroller::{GameState, Packet, PacketError, RobotInfo, StatusMessage, TeamInfo};
use proptest::prelude::*;

fn sample() -> Packet {
    let mut teams = [TeamInfo::default(); 2];
    for (t, team) in teams.iter_mut().enumerate() {
        team.team_number = 10 + t as u8;
        team.field_player_colour = t as u8;
        team.goalkeeper_colour = 5;
        team.goalkeeper = 1;
        team.score = 3 - t as u8;
        team.penalty_shot = 2;
        team.single_shots = 0x0102;
        team.message_budget = 1200;
        team.players[PLAYERS - 1] = RobotInfo { penalty: 7, secs_till_unpenalised: 30, warnings: 1, cautions: 2 };
    }
    Packet {
        packet_number: 200,
        players_per_team: 4,
        competition_type: 1,
        stopped: false,
        game_phase: 0,
        state: GameState::Playing,
        set_play: 4,
        first_half: true,
        kicking_team: 11,
        secs_remaining: -5,
        secondary_time: 300,
        teams,
    }
}

#[test]
fn sizes_and_offsets_follow_the_hsl_v19_layout() {
    assert_eq!(PACKET_SIZE, 198);
    assert_eq!(STATUS_SIZE, 32);
    let b = sample().encode();
    assert_eq!(&b[0..4], b"RGme");
    assert_eq!(b[4], 19);
    assert_eq!((b[5], b[6], b[7], b[8], b[9], b[10], b[11], b[12], b[13]), (200, 4, 1, 0, 0, 3, 4, 1, 11));
    assert_eq!(i16::from_le_bytes([b[14], b[15]]), -5);
    assert_eq!(i16::from_le_bytes([b[16], b[17]]), 300);
    for (t, o) in [(0u8, 18usize), (1, 108)] {
        assert_eq!(&b[o..o + 6], &[10 + t, t, 5, 1, 3 - t, 2]);
        assert_eq!(u16::from_le_bytes([b[o + 6], b[o + 7]]), 0x0102);
        assert_eq!(u16::from_le_bytes([b[o + 8], b[o + 9]]), 1200);
        let last = o + 10 + 4 * (PLAYERS - 1);
        assert_eq!(&b[last..last + 4], &[7, 30, 1, 2]);
    }
    assert_eq!(Packet::decode(&b), Ok(sample()));
}

#[test]
fn status_message_round_trips_with_its_layout() {
    let s = StatusMessage {
        player_num: 3,
        team_num: 12,
        fallen: true,
        pose: [1000.0, -500.0, 1.5],
        ball_age: -1.0,
        ball: [250.0, 0.0],
    };
    let b = s.encode();
    assert_eq!(&b[0..8], &[b'R', b'G', b'r', b't', 4, 3, 12, 1]);
    assert_eq!(f32::from_le_bytes([b[8], b[9], b[10], b[11]]), 1000.0);
    assert_eq!(f32::from_le_bytes([b[20], b[21], b[22], b[23]]), -1.0);
    assert_eq!(StatusMessage::decode(&b), Ok(s));
}

#[test]
fn bad_bytes_are_rejected_with_the_reason() {
    let good = sample().encode();
    assert_eq!(Packet::decode(&good[..100]), Err(PacketError::Length { expected: 198, got: 100 }));
    assert_eq!(Packet::decode(&[]), Err(PacketError::Length { expected: 198, got: 0 }));
    let mut b = good;
    b[0] = b'X';
    assert!(matches!(Packet::decode(&b), Err(PacketError::Header { .. })));
    let mut b = good;
    b[4] = 18;
    assert_eq!(Packet::decode(&b), Err(PacketError::Version { expected: 19, got: 18 }));
    let mut b = good;
    b[10] = 9;
    assert_eq!(Packet::decode(&b), Err(PacketError::Value { field: "state", offset: 10, value: 9 }));
    let mut b = good;
    b[12] = 2;
    assert_eq!(Packet::decode(&b), Err(PacketError::Value { field: "firstHalf", offset: 12, value: 2 }));
    let msg = Packet::decode(&good[..3]).unwrap_err().to_string();
    assert!(msg.contains("3 bytes") && msg.contains("198"), "{msg}");
    let mut s = StatusMessage::decode(&[0; 32]).unwrap_err().to_string();
    assert!(s.contains("RGrt"), "{s}");
    s = StatusMessage::decode(&[0; 31]).unwrap_err().to_string();
    assert!(s.contains("31"), "{s}");
}

proptest! {
    #[test]
    fn decoding_any_bytes_never_panics_and_accepted_bytes_re_encode_exactly(
        mut bytes in proptest::collection::vec(any::<u8>(), 0..260),
        fix in any::<bool>(),
    ) {
        if fix && bytes.len() >= 13 {
            // Make it mostly valid, so the field checks are reached.
            bytes[0..4].copy_from_slice(b"RGme");
            bytes[4] = 19;
            bytes[8] %= 2;
            bytes[10] %= 6;
            bytes[12] %= 3;
            bytes.resize(PACKET_SIZE, 0);
        }
        if let Ok(p) = Packet::decode(&bytes) {
            prop_assert_eq!(&p.encode()[..], &bytes[..]);
        }
        if let Ok(s) = StatusMessage::decode(&bytes) {
            prop_assert_eq!(&s.encode()[..], &bytes[..]);
        }
    }

    #[test]
    fn every_packet_round_trips(number in any::<u8>(), secs in any::<i16>(), state in 0u8..5, score in any::<u8>()) {
        let mut p = sample();
        p.packet_number = number;
        p.secs_remaining = secs;
        p.state = GameState::from_code(state).unwrap();
        p.teams[1].score = score;
        prop_assert_eq!(Packet::decode(&p.encode()), Ok(p));
    }
}

mod legacy_hl12 {
    use nbh_net::gamecontroller::PacketError;
    use nbh_net::gamecontroller::hl12::{HL_PACKET_SIZE, HL_PICKUP_OR_INCAPABLE, HL_RETURN_SIZE, HlPacket, HlReturn};
    use proptest::prelude::*;

    fn sample() -> HlPacket {
        let mut hsl = super::sample();
        hsl.teams[0].players[10] =
            nbh_net::gamecontroller::RobotInfo { penalty: 7, secs_till_unpenalised: 30, warnings: 1, cautions: 0 };
        let mut p = HlPacket::from_hsl(&hsl);
        p.secondary_state_info = [1, 2, 3, 4];
        p.teams[1].coach_message[252] = 0xAB;
        p.teams[0].players[10].red_cards = 1;
        p
    }

    #[test]
    fn sizes_offsets_and_round_trip_follow_the_hl_v12_layout() {
        assert_eq!((HL_PACKET_SIZE, HL_RETURN_SIZE), (688, 8));
        let p = sample();
        let b = p.encode();
        assert_eq!(&b[0..6], &[b'R', b'G', b'm', b'e', 12, 0]);
        assert_eq!((b[6], b[7], b[9], b[10], b[11]), (200, 4, 3, 1, 11));
        assert_eq!(&b[13..17], &[1, 2, 3, 4]);
        assert_eq!(u16::from_le_bytes([b[20], b[21]]), 0, "negative HSL time becomes 0");
        assert_eq!(u16::from_le_bytes([b[22], b[23]]), 300);
        assert_eq!((b[24], b[26], b[356], b[358]), (10, 3, 11, 2));
        assert_eq!(b[356 + 7 + 252], 0xAB);
        // Team 0's last player: penalty mapped to the HL code, 30 s, red card; team 0 keeper is 1.
        let last = 24 + 266 + 6 * 10;
        assert_eq!(&b[last..last + 6], &[HL_PICKUP_OR_INCAPABLE, 30, 1, 0, 1, 0]);
        assert_eq!(b[24 + 266 + 5], 1, "goalkeeper flag of player 1");
        assert_eq!(HlPacket::decode(&b), Ok(p));
        let r = HlReturn { team: 10, player: 2, message: 2 };
        assert_eq!(r.encode(), [b'R', b'G', b'r', b't', 2, 10, 2, 2]);
        assert_eq!(HlReturn::decode(&r.encode()), Ok(r));
    }

    #[test]
    fn bad_bytes_are_rejected() {
        let b = sample().encode();
        assert_eq!(HlPacket::decode(&b[..687]), Err(PacketError::Length { expected: 688, got: 687 }));
        let mut x = b;
        x[5] = 1;
        assert_eq!(HlPacket::decode(&x), Err(PacketError::Version { expected: 12, got: 268 }));
        let mut x = b;
        x[24 + 266 + 5] = 7;
        assert!(matches!(HlPacket::decode(&x), Err(PacketError::Value { field: "goalKeeper", .. })));
        assert!(matches!(HlReturn::decode(b"RGrt\x02\x01\x01\x03"), Err(PacketError::Value { field: "message", .. })));
    }

    proptest! {
        #[test]
        fn decoding_any_bytes_never_panics(mut bytes in proptest::collection::vec(any::<u8>(), 0..700), fix in any::<bool>()) {
            if fix && bytes.len() >= 12 {
                bytes[0..6].copy_from_slice(&[b'R', b'G', b'm', b'e', 12, 0]);
                bytes[9] %= 6;
                bytes[10] %= 2;
                bytes.resize(HL_PACKET_SIZE, 0);
            }
            if let Ok(p) = HlPacket::decode(&bytes) {
                prop_assert_eq!(&p.encode()[..], &bytes[..]);
            }
            if let Ok(r) = HlReturn::decode(&bytes) {
                prop_assert_eq!(&r.encode()[..], &bytes[..]);
            }
        }
    }
}
