//! The team message: its layout, round trips, the tag, and a receiver that rejects and counts
//! forged, replayed, stale, truncated, oversized, wrong-team and malformed messages; no decoder
//! panics on arbitrary bytes.

use nbh_net::team::{
    Counts, KeyError, MAX_DATAGRAM, MESSAGE_SIZE, REPLAY_WINDOW, Receiver, Reject, TeamKey, TeamMessage, team_port,
};
use proptest::prelude::*;

const SECRET: &[u8] = b"a team secret of some length";

fn key(team: u8) -> TeamKey {
    TeamKey::derive(SECRET, team).expect("key")
}

fn sample() -> TeamMessage {
    TeamMessage {
        team: 12,
        player: 3,
        sequence: 0x0102_0304,
        time_ms: 0x0A0B_0C0D,
        role: 1,
        fallen: true,
        claim: true,
        pose: [1.5, -2.0, 0.25],
        pose_cov: [0.01, 0.002, 0.003, 0.04, 0.005, 0.06],
        pose_conf: 0.75,
        ball: [0.5, 0.125],
        ball_velocity: [-1.0, 2.0],
        ball_conf: 0.5,
        time_to_ball: 7.0,
        utility: 0.9,
    }
}

fn f32_at(b: &[u8], at: usize) -> f32 {
    f32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

#[test]
fn layout_follows_the_documented_offsets() {
    assert_eq!(MESSAGE_SIZE, 120);
    const { assert!(MESSAGE_SIZE <= MAX_DATAGRAM) };
    assert_eq!(team_port(12), 10_012);
    let b = sample().encode(&key(12));
    assert_eq!(&b[0..12], &[b'N', b'B', b'T', b'M', 1, 12, 3, 1, 0b11, 0, 0, 0]);
    assert_eq!(u32::from_le_bytes(b[12..16].try_into().unwrap()), 0x0102_0304);
    assert_eq!(u32::from_le_bytes(b[16..20].try_into().unwrap()), 0x0A0B_0C0D);
    let at = |k: usize| f32_at(&b, 20 + 4 * k);
    assert_eq!([at(0), at(1), at(2)], [1.5, -2.0, 0.25], "pose at 20");
    assert_eq!([at(3), at(8)], [0.01, 0.06], "covariance xx at 32, θθ at 52");
    assert_eq!(f32_at(&b, 56), 0.75, "pose confidence");
    assert_eq!([f32_at(&b, 60), f32_at(&b, 64)], [0.5, 0.125], "ball");
    assert_eq!([f32_at(&b, 68), f32_at(&b, 72)], [-1.0, 2.0], "ball velocity");
    assert_eq!([f32_at(&b, 76), f32_at(&b, 80), f32_at(&b, 84)], [0.5, 7.0, 0.9]);
    // The tag is HMAC-SHA256 over bytes 0..88: a message signed differently differs only there.
    let other = sample().encode(&key(13));
    assert_eq!(b[..88], other[..88]);
    assert_ne!(b[88..], other[88..]);
    assert_eq!(TeamMessage::decode(&b, 12, &key(12)), Ok(sample()));
}

#[test]
fn every_changed_byte_is_rejected() {
    let good = sample().encode(&key(12));
    for i in 0..MESSAGE_SIZE {
        for flip in [0x01u8, 0x80] {
            let mut b = good;
            b[i] ^= flip;
            let r = TeamMessage::decode(&b, 12, &key(12));
            assert!(r.is_err(), "byte {i} ^ {flip:#x} accepted");
        }
    }
}

#[test]
fn keys_need_a_real_secret_and_differ_per_team() {
    assert_eq!(TeamKey::derive(b"short", 1).unwrap_err(), KeyError { len: 5 });
    assert!(KeyError { len: 5 }.to_string().contains("at least 16"));
    let b = sample().encode(&key(12));
    assert_eq!(TeamMessage::decode(&b, 12, &key(13)), Err(Reject::Unauthenticated));
    let other_secret = TeamKey::derive(b"another secret, just as long", 12).unwrap();
    assert_eq!(TeamMessage::decode(&b, 12, &other_secret), Err(Reject::Unauthenticated));
}

#[test]
fn each_kind_of_bad_datagram_has_its_reason() {
    let k = key(12);
    let good = sample().encode(&k);
    assert_eq!(TeamMessage::decode(&[0; 513], 12, &k), Err(Reject::Oversized { len: 513 }));
    assert!(matches!(TeamMessage::decode(&good[..119], 12, &k), Err(Reject::Malformed { .. })));
    assert!(matches!(TeamMessage::decode(&[], 12, &k), Err(Reject::Malformed { .. })));
    let mut long = good.to_vec();
    long.push(0);
    assert!(matches!(TeamMessage::decode(&long, 12, &k), Err(Reject::Malformed { .. })));
    let mut v2 = good;
    v2[4] = 2;
    assert_eq!(TeamMessage::decode(&v2, 12, &k), Err(Reject::Version { got: 2 }));
    assert_eq!(TeamMessage::decode(&good, 34, &k), Err(Reject::WrongTeam { got: 12 }));
    // Authenticated but broken: a teammate's bug is named, not taken.
    for (m, what) in [
        (TeamMessage { player: 0, ..sample() }, "player"),
        (TeamMessage { player: 21, ..sample() }, "player"),
        (TeamMessage { role: 3, ..sample() }, "role"),
        (TeamMessage { utility: f32::NAN, ..sample() }, "finite"),
        (TeamMessage { pose: [f32::INFINITY, 0.0, 0.0], ..sample() }, "finite"),
    ] {
        match TeamMessage::decode(&m.encode(&k), 12, &k) {
            Err(Reject::Malformed { what: w }) => assert!(w.contains(what), "{w}"),
            other => panic!("{other:?}"),
        }
    }
    for r in [Reject::Oversized { len: 600 }, Reject::Unauthenticated, Reject::Stale { player: 2, age_ms: 900 }] {
        assert!(!r.to_string().is_empty());
    }
}

fn message(player: u8, sequence: u32, time_ms: u32) -> TeamMessage {
    TeamMessage { player, sequence, time_ms, ..sample() }
}

#[test]
fn the_receiver_counts_every_kind_of_drop() {
    let k = key(12);
    let mut rx = Receiver::new(12, 1, k.clone(), 500);
    let send = |m: TeamMessage| m.encode(&k);
    // Sender 3's clock is 10 s behind ours; deliveries take 20 ms.
    let first = send(message(3, 100, 0));
    assert_eq!(rx.accept(&first, 10_020).map(|a| a.age_ms), Ok(0));
    assert_eq!(rx.accept(&first, 10_021), Err(Reject::Replayed { player: 3, sequence: 100 }), "the same bytes again");
    // Reordered within the window: accepted once.
    assert!(rx.accept(&send(message(3, 105, 50)), 10_070).is_ok());
    assert_eq!(rx.accept(&send(message(3, 103, 30)), 10_075).map(|a| a.age_ms), Ok(25));
    assert!(matches!(rx.accept(&send(message(3, 103, 30)), 10_076), Err(Reject::Replayed { .. })));
    // Far below the newest: outside the window.
    assert!(matches!(rx.accept(&send(message(3, 105 - REPLAY_WINDOW, 40)), 10_080), Err(Reject::Replayed { .. })));
    // Delivered 600 ms later than the fastest: stale (and the window is left as it was).
    assert_eq!(rx.accept(&send(message(3, 106, 100)), 10_720), Err(Reject::Stale { player: 3, age_ms: 600 }));
    assert!(rx.accept(&send(message(3, 106, 110)), 10_130).is_ok(), "106 was not taken by the stale copy");
    // Own, wrong team, forged, oversized, truncated, malformed.
    assert_eq!(rx.accept(&send(message(1, 1, 0)), 10_200), Err(Reject::Own));
    let theirs = TeamMessage { team: 34, ..message(2, 1, 0) }.encode(&key(34));
    assert_eq!(rx.accept(&theirs, 10_200), Err(Reject::WrongTeam { got: 34 }));
    let mut forged = send(message(2, 1, 0));
    forged[60] ^= 1;
    assert_eq!(rx.accept(&forged, 10_200), Err(Reject::Unauthenticated));
    assert!(matches!(rx.accept(&[7; 600], 10_200), Err(Reject::Oversized { len: 600 })));
    assert!(matches!(rx.accept(&first[..50], 10_200), Err(Reject::Malformed { .. })));
    assert!(matches!(rx.accept(b"RGme", 10_200), Err(Reject::Malformed { .. })));
    let mut v9 = first;
    v9[4] = 9;
    assert_eq!(rx.accept(&v9, 10_200), Err(Reject::Version { got: 9 }));
    assert_eq!(
        rx.counts(),
        Counts {
            accepted: 4,
            oversized: 1,
            malformed: 2,
            version: 1,
            wrong_team: 1,
            unauthenticated: 1,
            replayed: 3,
            stale: 1,
            own: 1
        }
    );
    assert_eq!(rx.counts().dropped(), 11);
}

#[test]
fn sequences_and_clocks_may_wrap() {
    let k = key(12);
    let mut rx = Receiver::new(12, 1, k.clone(), 500);
    assert!(rx.accept(&message(2, u32::MAX, u32::MAX - 5).encode(&k), 10).is_ok());
    assert!(rx.accept(&message(2, 0, 20).encode(&k), 40).is_ok(), "0 follows u32::MAX");
    assert!(matches!(rx.accept(&message(2, u32::MAX, u32::MAX - 5).encode(&k), 41), Err(Reject::Replayed { .. })));
    assert_eq!(rx.counts().accepted, 2);
}

proptest! {
    #[test]
    fn arbitrary_bytes_never_panic_and_are_never_accepted(
        mut bytes in proptest::collection::vec(any::<u8>(), 0..700),
        fix in 0u8..3,
    ) {
        // Make some of them look right up to the tag, so every check is reached.
        if fix > 0 && bytes.len() >= 12 {
            bytes[0..5].copy_from_slice(b"NBTM\x01");
            bytes[5] = 12;
            bytes.resize(MESSAGE_SIZE, 0);
        }
        let k = key(12);
        prop_assert!(TeamMessage::decode(&bytes, 12, &k).is_err());
        let mut rx = Receiver::new(12, 1, k, 500);
        prop_assert!(rx.accept(&bytes, 0).is_err());
        prop_assert_eq!(rx.counts().dropped(), 1);
    }

    #[test]
    fn every_message_round_trips(
        player in 1u8..=20,
        sequence in any::<u32>(),
        time_ms in any::<u32>(),
        role in 0u8..3,
        flags in 0u8..4,
        numbers in proptest::array::uniform17(-1e6f32..1e6),
    ) {
        let n = numbers;
        let m = TeamMessage {
            team: 7,
            player,
            sequence,
            time_ms,
            role,
            fallen: flags & 1 != 0,
            claim: flags & 2 != 0,
            pose: [n[0], n[1], n[2]],
            pose_cov: [n[3], n[4], n[5], n[6], n[7], n[8]],
            pose_conf: n[9],
            ball: [n[10], n[11]],
            ball_velocity: [n[12], n[13]],
            ball_conf: n[14],
            time_to_ball: n[15],
            utility: n[16],
        };
        prop_assert_eq!(TeamMessage::decode(&m.encode(&key(7)), 7, &key(7)), Ok(m));
    }
}
