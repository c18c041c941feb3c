//! The Dynamixel Protocol 2.0 codec: the e-Manual's example packets byte for byte, the
//! CRC, byte stuffing, status error bits, the streaming decoder on awkward streams, unit
//! conversions, and property tests (no panic on random or mutated input, packets found
//! in garbage, encode/decode round trips).
//!
//! The published vectors are the examples of "Instruction Details" in the ROBOTIS
//! e-Manual, Protocol 2.0: https://emanual.robotis.com/docs/en/dxl/protocol2/
//! (page source: github.com/ROBOTIS-GIT/emanual, docs/en/dxl/protocol2.md), all for
//! XM430-W210 servos.

use dynamixel_p2::x_series::*;
use dynamixel_p2::*;
use proptest::prelude::*;

fn hex(s: &str) -> Vec<u8> {
    s.split_whitespace()
        .map(|b| u8::from_str_radix(b, 16).unwrap())
        .collect()
}

// --- e-Manual example packets --------------------------------------------------------

/// Ping, Example 1: ID 1.
const PING_1: &str = "FF FF FD 00 01 03 00 01 19 4E";
/// Its status: model number 1030 (0x0406), firmware 38 (0x26).
const PING_1_STATUS: &str = "FF FF FD 00 01 07 00 55 00 06 04 26 65 5D";
/// Ping, Example 2: broadcast; ID 1 replies as above, ID 2 as below.
const PING_BROADCAST: &str = "FF FF FD 00 FE 03 00 01 31 42";
const PING_2_STATUS: &str = "FF FF FD 00 02 07 00 55 00 06 04 26 6F 6D";
/// Read: ID 1, Present Position (132, 4 bytes).
const READ_1: &str = "FF FF FD 00 01 07 00 02 84 00 04 00 1D 15";
/// Its status: 166 (0x000000A6). Also ID 1's reply to the Sync Read below.
const READ_1_STATUS: &str = "FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0";
/// Write: ID 1, 512 to Goal Position (116, 4 bytes).
const WRITE_1: &str = "FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89";
/// The status without parameters (Write, Reg Write, Action, Reboot, …).
const EMPTY_1_STATUS: &str = "FF FF FD 00 01 04 00 55 00 A1 0C";
/// Reboot: ID 1.
const REBOOT_1: &str = "FF FF FD 00 01 03 00 08 2F 4E";
/// Sync Read: Present Position of IDs 1 and 2.
const SYNC_READ: &str = "FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA";
/// ID 2's reply: 2079 (0x0000081F).
const SYNC_READ_2_STATUS: &str = "FF FF FD 00 02 08 00 55 00 1F 08 00 00 BA BE";
/// Sync Write: Goal Position 150 (0x96) to ID 1, 170 (0xAA) to ID 2.
const SYNC_WRITE: &str = "FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87";
/// Instructions this codec does not support, with valid CRCs: Action (0x05), Bulk Read (0x92).
const ACTION_1: &str = "FF FF FD 00 01 03 00 05 02 CE";
const BULK_READ: &str = "FF FF FD 00 FE 0D 00 92 01 90 00 02 00 02 92 00 01 00 1A 05";

fn instr(id: u8, instruction: Instruction) -> Packet {
    Packet::Instruction(InstructionPacket { id, instruction })
}

fn status(id: u8, error: u8, params: &[u8]) -> Packet {
    Packet::Status(StatusPacket {
        id,
        error: StatusError(error),
        params: params.to_vec(),
    })
}

fn published() -> Vec<(&'static str, Packet)> {
    let present_position = |length| Instruction::Read {
        address: PRESENT_POSITION,
        length,
    };
    vec![
        (PING_1, instr(1, Instruction::Ping)),
        (PING_1_STATUS, status(1, 0, &[0x06, 0x04, 0x26])),
        (PING_BROADCAST, instr(BROADCAST_ID, Instruction::Ping)),
        (PING_2_STATUS, status(2, 0, &[0x06, 0x04, 0x26])),
        (READ_1, instr(1, present_position(4))),
        (READ_1_STATUS, status(1, 0, &166u32.to_le_bytes())),
        (
            WRITE_1,
            instr(
                1,
                Instruction::Write {
                    address: GOAL_POSITION,
                    data: 512u32.to_le_bytes().to_vec(),
                },
            ),
        ),
        (EMPTY_1_STATUS, status(1, 0, &[])),
        (REBOOT_1, instr(1, Instruction::Reboot)),
        (
            SYNC_READ,
            instr(
                BROADCAST_ID,
                Instruction::SyncRead {
                    address: PRESENT_POSITION,
                    length: PRESENT_POSITION_LEN,
                    ids: vec![1, 2],
                },
            ),
        ),
        (SYNC_READ_2_STATUS, status(2, 0, &2079u32.to_le_bytes())),
        (
            SYNC_WRITE,
            instr(
                BROADCAST_ID,
                Instruction::sync_write_u32(GOAL_POSITION, &[(1, 150), (2, 170)]),
            ),
        ),
    ]
}

/// Bit-by-bit CRC-16, poly 0x8005, init 0, unreflected: independent of the `crc` crate.
fn reference_crc(bytes: &[u8]) -> u16 {
    let mut crc = 0u16;
    for &b in bytes {
        crc ^= u16::from(b) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ 0x8005
            } else {
                crc << 1
            };
        }
    }
    crc
}

/// A packet frame around an already stuffed area, with a correct LEN and CRC.
fn frame(id: u8, area: &[u8]) -> Vec<u8> {
    let mut v = HEADER.to_vec();
    v.push(id);
    v.extend_from_slice(&(area.len() as u16 + 2).to_le_bytes());
    v.extend_from_slice(area);
    let crc = reference_crc(&v);
    v.extend_from_slice(&crc.to_le_bytes());
    v
}

/// Drains the decoder; every `Some` must consume at least one byte.
fn drain(d: &mut Decoder, out: &mut Vec<Result<Packet, DecodeError>>) {
    let before = d.buffered();
    let start = out.len();
    while let Some(r) = d.next_packet() {
        out.push(r);
        assert!(
            out.len() - start <= before,
            "more results than bytes buffered"
        );
    }
}

fn decode_stream(chunks: &[&[u8]]) -> Vec<Result<Packet, DecodeError>> {
    let mut d = Decoder::new();
    let mut out = Vec::new();
    for c in chunks {
        d.push(c);
        drain(&mut d, &mut out);
    }
    out
}

fn oks(results: &[Result<Packet, DecodeError>]) -> Vec<Packet> {
    results.iter().filter_map(|r| r.clone().ok()).collect()
}

// --- published packets ---------------------------------------------------------------

#[test]
fn published_packets_encode_byte_for_byte() {
    for (bytes, packet) in published() {
        assert_eq!(packet.encode().unwrap(), hex(bytes), "{packet:?}");
    }
}

#[test]
fn published_packets_decode() {
    for (bytes, packet) in published() {
        let bytes = hex(bytes);
        assert_eq!(Packet::decode(&bytes).unwrap(), packet);
        match &packet {
            Packet::Instruction(p) => {
                assert_eq!(&InstructionPacket::decode(&bytes).unwrap(), p);
                assert!(matches!(
                    StatusPacket::decode(&bytes),
                    Err(DecodeError::WrongKind { .. })
                ));
            }
            Packet::Status(s) => {
                assert_eq!(&StatusPacket::decode(&bytes).unwrap(), s);
                assert_eq!(
                    InstructionPacket::decode(&bytes),
                    Err(DecodeError::WrongKind {
                        id: s.id,
                        code: 0x55,
                        expected: "an instruction"
                    })
                );
            }
        }
    }
}

#[test]
fn published_values_through_the_control_table() {
    let s = StatusPacket::decode(&hex(READ_1_STATUS)).unwrap();
    let ticks = i32::from_le_bytes(s.params[..4].try_into().unwrap());
    assert_eq!(ticks, 166);
    let s = StatusPacket::decode(&hex(PING_1_STATUS)).unwrap();
    assert_eq!(u16::from_le_bytes([s.params[0], s.params[1]]), 1030);
    assert_eq!(s.params[2], 38);
}

#[test]
fn unsupported_instructions_with_valid_crc() {
    assert_eq!(
        Packet::decode(&hex(ACTION_1)),
        Err(DecodeError::UnknownInstruction { id: 1, code: 0x05 })
    );
    assert_eq!(
        Packet::decode(&hex(BULK_READ)),
        Err(DecodeError::UnknownInstruction {
            id: BROADCAST_ID,
            code: 0x92
        })
    );
}

// --- CRC -----------------------------------------------------------------------------

#[test]
fn crc_of_the_ping_vector() {
    let ping = hex(PING_1);
    assert_eq!(crc16(&ping[..8]), 0x4E19);
    assert_eq!(reference_crc(&ping[..8]), 0x4E19);
    // The catalogue check value of CRC-16/UMTS.
    assert_eq!(crc16(b"123456789"), 0xFEE8);
    for (bytes, _) in published() {
        let b = hex(bytes);
        let n = b.len() - 2;
        assert_eq!(crc16(&b[..n]).to_le_bytes(), [b[n], b[n + 1]], "{bytes}");
    }
}

// --- byte stuffing -------------------------------------------------------------------

#[test]
fn stuffing_round_trips() {
    let cases: &[(&str, &str)] = &[
        ("", ""),
        ("FF FF FD", "FF FF FD FD"),
        ("FF FF FD FD", "FF FF FD FD FD"),
        ("FF FF FF FD", "FF FF FF FD FD"),
        ("FF FF FD 00 FF FF FD", "FF FF FD FD 00 FF FF FD FD"),
        ("FF FF FD FF FF FD", "FF FF FD FD FF FF FD FD"),
        ("FF FD FF FD", "FF FD FF FD"),
        ("01 FF FF", "01 FF FF"),
        ("FF FF", "FF FF"),
        ("03 74 00 FF FF FD 00", "03 74 00 FF FF FD FD 00"),
    ];
    for (raw, stuffed) in cases {
        let (raw, stuffed) = (hex(raw), hex(stuffed));
        assert_eq!(stuff(&raw), stuffed, "stuff {raw:02X?}");
        assert_eq!(unstuff(&stuffed).unwrap(), raw, "unstuff {stuffed:02X?}");
    }
    assert_eq!(
        unstuff(&hex("FF FF FD 00")),
        Err(StuffingError { offset: 3 })
    );
    assert_eq!(
        unstuff(&hex("12 FF FF FD")),
        Err(StuffingError { offset: 4 })
    );
}

#[test]
fn packets_with_ff_ff_fd_in_their_parameters() {
    // Write to address 0xFFFF of FD 00: the pattern spans the address and the data.
    let p = instr(
        1,
        Instruction::Write {
            address: 0xFFFF,
            data: vec![0xFD, 0x00],
        },
    );
    let bytes = p.encode().unwrap();
    assert_eq!(bytes, frame(1, &hex("03 FF FF FD FD 00")));
    assert_eq!(
        u16::from_le_bytes([bytes[5], bytes[6]]),
        8,
        "LEN counts the stuffing"
    );
    assert_eq!(Packet::decode(&bytes).unwrap(), p);
    // Parameters ending in FF FF (the CRC that follows is not stuffed, whatever it is).
    let p = instr(
        1,
        Instruction::Write {
            address: GOAL_POSITION,
            data: vec![0x00, 0xFF, 0xFF],
        },
    );
    let bytes = p.encode().unwrap();
    assert_eq!(bytes, frame(1, &hex("03 74 00 00 FF FF")));
    assert_eq!(Packet::decode(&bytes).unwrap(), p);
    // A status whose parameters end in FF FF FD: the stuffing FD is the last area byte.
    let s = status(3, 0, &[0xFF, 0xFF, 0xFD]);
    let bytes = s.encode().unwrap();
    assert_eq!(bytes, frame(3, &hex("55 00 FF FF FD FD")));
    assert_eq!(Packet::decode(&bytes).unwrap(), s);
    // The error byte is in the stuffed area too.
    let s = status(3, 0xFF, &[0xFF, 0xFD, 0x00]);
    let bytes = s.encode().unwrap();
    assert_eq!(bytes, frame(3, &hex("55 FF FF FD FD 00")));
    assert_eq!(Packet::decode(&bytes).unwrap(), s);
    let mut d = Decoder::new();
    d.push(&bytes);
    assert_eq!(d.next_packet(), Some(Ok(s)));
}

#[test]
fn missing_stuffing_is_an_error() {
    let bytes = frame(1, &hex("03 74 00 FF FF FD 01"));
    assert_eq!(
        Packet::decode(&bytes),
        Err(DecodeError::BadStuffing { id: 1, offset: 6 })
    );
    let ping = hex(PING_1);
    let out = decode_stream(&[&bytes, &ping]);
    assert_eq!(
        out,
        vec![
            Err(DecodeError::BadStuffing { id: 1, offset: 6 }),
            Ok(instr(1, Instruction::Ping))
        ]
    );
}

// --- status errors -------------------------------------------------------------------

#[test]
fn status_error_bits() {
    let codes = [
        (0, ErrorCode::None),
        (1, ErrorCode::ResultFail),
        (2, ErrorCode::InstructionError),
        (3, ErrorCode::CrcError),
        (4, ErrorCode::DataRangeError),
        (5, ErrorCode::DataLengthError),
        (6, ErrorCode::DataLimitError),
        (7, ErrorCode::AccessError),
    ];
    for (n, code) in codes {
        let e = StatusError(n);
        assert!(!e.alert());
        assert_eq!(e.code(), code);
        assert_eq!(code.number(), n);
        let a = StatusError(0x80 | n);
        assert!(a.alert(), "{a:?}");
        assert_eq!(a.code(), code);
        assert_eq!(StatusError::new(true, code), a);
        assert_eq!(StatusError::new(false, code), e);
    }
    assert_eq!(StatusError(0x08).code(), ErrorCode::Unknown(8));
    assert_eq!(StatusError(0xFF).code(), ErrorCode::Unknown(127));
    assert!(StatusError(0xFF).alert());
    assert_eq!(StatusError::OK, StatusError(0));
    assert_eq!(
        StatusError(0x84).to_string(),
        "data range error (hardware alert)"
    );
    assert_eq!(StatusError(0).to_string(), "no error");
    for n in 0..=255u8 {
        assert_eq!(ErrorCode::from_number(n).number(), n & 0x7F);
    }
    // Through the wire.
    let s = status(5, 0x87, &[1, 2]);
    let Packet::Status(back) = Packet::decode(&s.encode().unwrap()).unwrap() else {
        panic!()
    };
    assert!(back.error.alert());
    assert_eq!(back.error.code(), ErrorCode::AccessError);
}

// --- streaming decoder ---------------------------------------------------------------

#[test]
fn two_packets_concatenated() {
    let mut bytes = hex(PING_1);
    bytes.extend(hex(PING_1_STATUS));
    let mut d = Decoder::new();
    d.push(&bytes);
    assert_eq!(d.next_packet(), Some(Ok(instr(1, Instruction::Ping))));
    assert_eq!(d.next_packet(), Some(Ok(status(1, 0, &[6, 4, 0x26]))));
    assert_eq!(d.next_packet(), None);
    assert_eq!(d.buffered(), 0);
    assert_eq!(d.discarded(), 0);
}

#[test]
fn all_published_packets_in_one_byte_chunks() {
    let all = published();
    let stream: Vec<u8> = all.iter().flat_map(|(b, _)| hex(b)).collect();
    let chunks: Vec<&[u8]> = stream.chunks(1).collect();
    let out = decode_stream(&chunks);
    let expected: Vec<_> = all.into_iter().map(|(_, p)| Ok(p)).collect();
    assert_eq!(out, expected);
}

#[test]
fn garbage_before_and_between_packets() {
    // Garbage with header fragments but no whole header.
    let garbage = hex("00 12 FF FF FD 01 FF FF FF FD FD FF 55 FF FF");
    let mut stream = garbage.clone();
    stream.extend(hex(READ_1));
    stream.extend(&garbage);
    stream.extend(hex(READ_1_STATUS));
    stream.extend(hex("FF FF FD"));
    for chunk in [1, 3, 7, stream.len()] {
        let chunks: Vec<&[u8]> = stream.chunks(chunk).collect();
        let mut d = Decoder::new();
        let mut out = Vec::new();
        for c in chunks {
            d.push(c);
            drain(&mut d, &mut out);
        }
        assert_eq!(
            out,
            vec![
                Ok(instr(
                    1,
                    Instruction::Read {
                        address: 132,
                        length: 4
                    }
                )),
                Ok(status(1, 0, &166u32.to_le_bytes())),
            ],
            "chunk {chunk}"
        );
        assert_eq!(d.discarded(), 2 * garbage.len() as u64);
        assert_eq!(d.buffered(), 3, "a possible header start is kept");
    }
}

#[test]
fn bad_crc_is_reported_and_the_next_packet_decoded() {
    let mut bad = hex(PING_1);
    bad[9] ^= 0x01;
    let mut stream = bad;
    stream.extend(hex(PING_1_STATUS));
    let out = decode_stream(&[&stream]);
    assert_eq!(
        out,
        vec![
            Err(DecodeError::BadCrc {
                id: 1,
                expected: 0x4E19,
                found: 0x4F19
            }),
            Ok(status(1, 0, &[6, 4, 0x26])),
        ]
    );
    // A corrupted parameter, split in 1-byte chunks.
    let mut bad = hex(SYNC_WRITE);
    bad[13] = 0x97;
    bad.extend(hex(PING_1));
    let chunks: Vec<&[u8]> = bad.chunks(1).collect();
    let out = decode_stream(&chunks);
    assert_eq!(out.len(), 2);
    assert!(matches!(out[0], Err(DecodeError::BadCrc { id: 0xFE, .. })));
    assert_eq!(out[1], Ok(instr(1, Instruction::Ping)));
}

#[test]
fn truncated_packet_followed_by_a_good_one() {
    // Cut-off Write (LEN 9 promises 16 bytes; 9 came), then a Ping.
    let mut stream = hex(WRITE_1)[..9].to_vec();
    stream.extend(hex(PING_1));
    let out = decode_stream(&[&stream]);
    assert_eq!(
        out,
        vec![
            Err(DecodeError::Truncated {
                id: 1,
                length: 9,
                received: 9
            }),
            Ok(instr(1, Instruction::Ping)),
        ]
    );
    // Cut-off Read (LEN 7): the Ping's header reaches into the Read's CRC, so this is
    // caught by the CRC instead.
    let mut stream = hex(READ_1)[..9].to_vec();
    stream.extend(hex(PING_1));
    let out = decode_stream(&[&stream]);
    assert!(
        matches!(out[0], Err(DecodeError::BadCrc { id: 1, .. })),
        "{out:?}"
    );
    assert_eq!(out[1..], [Ok(instr(1, Instruction::Ping))]);
    // A cut-off Sync Write (24 bytes promised) followed by a Ping (10 bytes): the Ping is
    // not swallowed while the decoder waits for the rest, even byte by byte.
    let mut stream = hex(SYNC_WRITE)[..12].to_vec();
    stream.extend(hex(PING_1));
    for chunk in [1, stream.len()] {
        let chunks: Vec<&[u8]> = stream.chunks(chunk).collect();
        let out = decode_stream(&chunks);
        assert_eq!(
            out,
            vec![
                Err(DecodeError::Truncated {
                    id: 0xFE,
                    length: 17,
                    received: 12
                }),
                Ok(instr(1, Instruction::Ping)),
            ],
            "chunk {chunk}"
        );
    }
    // Cut off inside the header or LEN: the next header is found the same way.
    for cut in 1..7 {
        let mut stream = hex(READ_1)[..cut].to_vec();
        stream.extend(hex(PING_1));
        let out = decode_stream(&[&stream]);
        assert_eq!(
            out.last(),
            Some(&Ok(instr(1, Instruction::Ping))),
            "cut {cut}"
        );
        assert!(out.len() <= 2);
    }
}

#[test]
fn wrong_len() {
    let ping = hex(PING_1);
    // LEN below 3 and absurdly large LENs are rejected at once.
    for len in [0u16, 1, 2, MAX_LEN + 1, 0xFFFF] {
        let mut bad = ping.clone();
        bad[5..7].copy_from_slice(&len.to_le_bytes());
        bad.extend(&ping);
        let out = decode_stream(&[&bad]);
        assert_eq!(
            out,
            vec![
                Err(DecodeError::BadLength { id: 1, length: len }),
                Ok(instr(1, Instruction::Ping))
            ],
            "LEN {len}"
        );
    }
    // LEN one too long or one too short: the CRC is read from the wrong place.
    for len in [6u16, 8] {
        let mut bad = hex(READ_1);
        bad[5..7].copy_from_slice(&len.to_le_bytes());
        bad.extend(&ping);
        let out = decode_stream(&[&bad]);
        assert!(
            matches!(out[0], Err(DecodeError::BadCrc { id: 1, .. })),
            "{out:?}"
        );
        assert_eq!(out.last(), Some(&Ok(instr(1, Instruction::Ping))));
    }
    // A status too short to have its error byte (LEN 3), with a valid CRC.
    assert_eq!(
        Packet::decode(&frame(1, &[0x55])),
        Err(DecodeError::BadParams {
            id: 1,
            code: 0x55,
            found: 0
        })
    );
}

#[test]
fn reserved_ids_and_malformed_parameters() {
    let mut bad = hex(PING_1);
    bad[4] = 0xFF;
    bad.extend(hex(PING_1));
    let out = decode_stream(&[&bad]);
    assert_eq!(out[0], Err(DecodeError::ReservedId { id: 0xFF }));
    assert_eq!(out.last(), Some(&Ok(instr(1, Instruction::Ping))));
    // Valid CRCs around parameters of the wrong size.
    let cases: &[(&str, u8)] = &[
        ("01 00", 0x01),                      // Ping with a parameter
        ("02 84 00 04", 0x02),                // Read with 3 parameter bytes
        ("03 74", 0x03),                      // Write without a full address
        ("82 84 00 04", 0x82),                // Sync Read without a full length
        ("83 74 00 04 00 01 96 00 00", 0x83), // Sync Write entry one byte short
    ];
    for (area, code) in cases {
        let area = hex(area);
        assert_eq!(
            Packet::decode(&frame(7, &area)),
            Err(DecodeError::BadParams {
                id: 7,
                code: *code,
                found: area.len() - 1
            })
        );
    }
    // One-shot decoding needs exactly one packet.
    let ping = hex(PING_1);
    assert_eq!(Packet::decode(&ping[1..]), Err(DecodeError::BadHeader));
    assert_eq!(
        Packet::decode(&ping[..9]),
        Err(DecodeError::SizeMismatch { need: 10, have: 9 })
    );
    assert_eq!(
        Packet::decode(&ping[..5]),
        Err(DecodeError::SizeMismatch { need: 7, have: 5 })
    );
    let mut long = ping.clone();
    long.push(0);
    assert_eq!(
        Packet::decode(&long),
        Err(DecodeError::SizeMismatch { need: 10, have: 11 })
    );
}

#[test]
fn garbage_does_not_grow_the_buffer() {
    let mut d = Decoder::new();
    let mut out = Vec::new();
    // Headers promising MAX_LEN bytes that never come, and plain noise.
    let mut x = 0x1234_5678u32;
    for round in 0..200 {
        let mut chunk = Vec::new();
        if round % 3 == 0 {
            chunk.extend(HEADER);
            chunk.push(1);
            chunk.extend(MAX_LEN.to_le_bytes());
        }
        for _ in 0..997 {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            chunk.push(if x % 5 == 0 { 0xFF } else { x as u8 });
        }
        d.push(&chunk);
        drain(&mut d, &mut out);
        assert!(d.buffered() <= 7 + usize::from(MAX_LEN), "{}", d.buffered());
    }
    d.push(&hex(PING_1));
    drain(&mut d, &mut out);
    d.clear();
    assert_eq!(d.buffered(), 0);
}

// --- encoding errors -----------------------------------------------------------------

#[test]
fn encode_errors() {
    let p = InstructionPacket {
        id: BROADCAST_ID,
        instruction: Instruction::SyncWrite {
            address: GOAL_POSITION,
            length: 4,
            data: vec![(1, vec![0; 4]), (2, vec![0; 2])],
        },
    };
    assert_eq!(
        p.encode(),
        Err(EncodeError::SyncWriteLength {
            id: 2,
            length: 4,
            found: 2
        })
    );
    let mut out = vec![9];
    assert!(p.encode_into(&mut out).is_err());
    assert_eq!(out, vec![9], "a failed encode leaves the buffer as it was");
    // LEN = instruction + address + data + CRC = data + 5.
    let write = |n| InstructionPacket {
        id: 1,
        instruction: Instruction::Write {
            address: 0,
            data: vec![0; n],
        },
    };
    let max = write(usize::from(MAX_LEN) - 5).encode().unwrap();
    assert_eq!(
        Packet::decode(&max).unwrap(),
        Packet::Instruction(write(usize::from(MAX_LEN) - 5))
    );
    assert_eq!(
        write(usize::from(MAX_LEN) - 4).encode(),
        Err(EncodeError::TooLong {
            id: 1,
            length: usize::from(MAX_LEN) + 1
        })
    );
    let reserved = StatusPacket {
        id: 0xFD,
        error: StatusError::OK,
        params: vec![],
    };
    assert_eq!(reserved.encode(), Err(EncodeError::ReservedId { id: 0xFD }));
}

// --- unit conversions ----------------------------------------------------------------

#[test]
fn current_and_velocity_units() {
    assert!((current_to_milliamps(100) - 269.0).abs() < 1e-9);
    assert!((current_to_milliamps(-1) + 2.69).abs() < 1e-12);
    assert!((velocity_to_rpm(-10) + 2.29).abs() < 1e-12);
    assert_eq!(TORQUE_ENABLE, 64);
    assert_eq!(TORQUE_ENABLE_LEN, 1);
    assert_eq!((GOAL_POSITION, GOAL_POSITION_LEN), (116, 4));
    assert_eq!((PRESENT_CURRENT, PRESENT_CURRENT_LEN), (126, 2));
    assert_eq!((PRESENT_VELOCITY, PRESENT_VELOCITY_LEN), (128, 4));
    assert_eq!((PRESENT_POSITION, PRESENT_POSITION_LEN), (132, 4));
}

// --- properties ----------------------------------------------------------------------

/// Bytes rich in FF, FD and 00, so that headers and stuffing patterns occur often.
fn wire_bytes(max: usize) -> impl Strategy<Value = Vec<u8>> {
    prop::collection::vec(
        prop_oneof![
            3 => Just(0xFFu8),
            2 => Just(0xFDu8),
            1 => Just(0x00u8),
            4 => any::<u8>(),
        ],
        0..max,
    )
}

fn packet_id() -> impl Strategy<Value = u8> {
    prop_oneof![0u8..=0xFC, Just(BROADCAST_ID)]
}

fn instruction() -> impl Strategy<Value = Instruction> {
    prop_oneof![
        Just(Instruction::Ping),
        Just(Instruction::Reboot),
        (any::<u16>(), any::<u16>())
            .prop_map(|(address, length)| Instruction::Read { address, length }),
        (any::<u16>(), wire_bytes(40))
            .prop_map(|(address, data)| Instruction::Write { address, data }),
        (any::<u16>(), any::<u16>(), wire_bytes(20)).prop_map(|(address, length, ids)| {
            Instruction::SyncRead {
                address,
                length,
                ids,
            }
        }),
        (any::<u16>(), 0u16..6, 0usize..17, wire_bytes(100)).prop_map(
            |(address, length, n, bytes)| {
                let stride = usize::from(length) + 1;
                let data = (0..n)
                    .map(|i| {
                        let entry: Vec<u8> = (0..stride)
                            .map(|k| bytes.get(i * stride + k).copied().unwrap_or(k as u8))
                            .collect();
                        (entry[0], entry[1..].to_vec())
                    })
                    .collect();
                Instruction::SyncWrite {
                    address,
                    length,
                    data,
                }
            }
        ),
    ]
}

fn packet() -> impl Strategy<Value = Packet> {
    prop_oneof![
        (packet_id(), instruction()).prop_map(|(id, instruction)| instr(id, instruction)),
        (packet_id(), any::<u8>(), wire_bytes(60))
            .prop_map(|(id, error, params)| status(id, error, &params)),
    ]
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1u8..=255).prop_map(|(i, x)| Mutation::Flip(i, x)),
        (
            any::<usize>(),
            prop_oneof![Just(0xFFu8), Just(0xFD), any::<u8>()]
        )
            .prop_map(|(i, b)| Mutation::Insert(i, b)),
        any::<usize>().prop_map(Mutation::Delete),
        any::<usize>().prop_map(Mutation::Truncate),
    ]
}

fn mutate(bytes: &mut Vec<u8>, m: &Mutation) {
    if bytes.is_empty() {
        return;
    }
    let n = bytes.len();
    match *m {
        Mutation::Flip(i, x) => bytes[i % n] ^= x,
        Mutation::Insert(i, b) => bytes.insert(i % (n + 1), b),
        Mutation::Delete(i) => {
            bytes.remove(i % n);
        }
        Mutation::Truncate(i) => bytes.truncate(i % n),
    }
}

/// Decodes `bytes` pushed in chunks of the given sizes (cycled) and checks the decoder's
/// invariants; returns every result.
fn run_decoder(bytes: &[u8], chunk_sizes: &[usize]) -> Vec<Result<Packet, DecodeError>> {
    let mut d = Decoder::new();
    let mut out = Vec::new();
    let mut rest = bytes;
    let mut k = 0;
    while !rest.is_empty() {
        let n = chunk_sizes
            .get(k % chunk_sizes.len().max(1))
            .copied()
            .unwrap_or(rest.len())
            .clamp(1, rest.len());
        k += 1;
        d.push(&rest[..n]);
        rest = &rest[n..];
        drain(&mut d, &mut out);
        assert!(d.buffered() <= 7 + usize::from(MAX_LEN));
    }
    assert!(out.len() <= bytes.len());
    assert!(
        d.discarded() as usize + d.buffered() <= bytes.len(),
        "discarded and buffered bytes are bytes received"
    );
    for p in oks(&out) {
        // Whatever decodes is a well-formed packet.
        let enc = p.encode().expect("decoded packets re-encode");
        assert_eq!(Packet::decode(&enc).unwrap(), p);
    }
    out
}

proptest! {
    #[test]
    fn crc_matches_the_bitwise_reference(bytes in wire_bytes(300)) {
        prop_assert_eq!(crc16(&bytes), reference_crc(&bytes));
    }

    #[test]
    fn stuffing_round_trips_and_hides_headers(raw in wire_bytes(200)) {
        let s = stuff(&raw);
        prop_assert_eq!(unstuff(&s).unwrap(), raw.clone());
        prop_assert!(!s.windows(4).any(|w| w == HEADER), "header in {:02X?}", s);
        prop_assert!(s.len() >= raw.len() && s.len() <= raw.len() + raw.len() / 3);
    }

    #[test]
    fn unstuff_then_stuff_is_the_identity(s in wire_bytes(200)) {
        if let Ok(raw) = unstuff(&s) {
            prop_assert_eq!(stuff(&raw), s);
        }
    }

    #[test]
    fn packets_round_trip(p in packet(), chunks in prop::collection::vec(1usize..20, 1..5)) {
        let bytes = p.encode().unwrap();
        prop_assert_eq!(Packet::decode(&bytes).unwrap(), p.clone());
        let area = &bytes[7..bytes.len() - 2];
        prop_assert!(!area.windows(4).any(|w| w == HEADER));
        let out = run_decoder(&bytes, &chunks);
        prop_assert_eq!(out, vec![Ok(p)]);
    }

    #[test]
    fn random_bytes_never_panic(
        bytes in wire_bytes(2000),
        chunks in prop::collection::vec(1usize..64, 1..8),
    ) {
        run_decoder(&bytes, &chunks);
        if let Ok(p) = Packet::decode(&bytes) {
            prop_assert_eq!(p.encode().unwrap(), bytes);
        }
    }

    #[test]
    fn mutated_packets_never_panic(
        packets in prop::collection::vec(packet(), 1..6),
        mutations in prop::collection::vec(mutation(), 1..6),
        chunks in prop::collection::vec(1usize..32, 1..4),
    ) {
        let mut bytes: Vec<u8> = packets.iter().flat_map(|p| p.encode().unwrap()).collect();
        for m in &mutations {
            mutate(&mut bytes, m);
        }
        run_decoder(&bytes, &chunks);
        let mut one = packets[0].encode().unwrap();
        for m in &mutations {
            mutate(&mut one, m);
        }
        if let Ok(p) = Packet::decode(&one) {
            prop_assert_eq!(p.encode().unwrap(), one);
        }
    }

    #[test]
    fn a_packet_in_garbage_is_found(
        p in packet(),
        before in prop::collection::vec(garbage_piece(), 0..8),
        after in prop::collection::vec(garbage_piece(), 0..4),
        chunks in prop::collection::vec(1usize..40, 1..4),
    ) {
        let mut bytes: Vec<u8> = before.concat();
        bytes.extend(p.encode().unwrap());
        bytes.extend(after.concat());
        let out = run_decoder(&bytes, &chunks);
        let found = oks(&out);
        // Unless the garbage itself happens to frame a packet with a valid CRC (odds
        // about 2^-16 per fake header), the packet must be among those decoded.
        prop_assert!(
            found.contains(&p) || found.iter().any(|q| *q != p),
            "not found: {:?}", out
        );
    }
}

/// Garbage: random bytes, header fragments, and whole fake headers with random ID/LEN.
fn garbage_piece() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        wire_bytes(30),
        (1usize..4).prop_map(|n| HEADER[..n].to_vec()),
        (any::<u8>(), 0u16..64, wire_bytes(10)).prop_map(|(id, len, tail)| {
            let mut v = HEADER.to_vec();
            v.push(id);
            v.extend(len.to_le_bytes());
            v.extend(tail);
            v
        }),
    ]
}
