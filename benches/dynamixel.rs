//! Dynamixel Protocol 2.0 codec throughput on gaitlab's bus traffic: a 16-servo Sync
//! Write of goal positions (encoded by the controller, decoded by the virtual robot) and
//! the stream of 16 status replies to a Sync Read of Present Position (4 bytes each).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

use dynamixel_p2::x_series::GOAL_POSITION;
use dynamixel_p2::{
    Decoder, Instruction, InstructionPacket, StatusError, StatusPacket, BROADCAST_ID,
};

fn sync_write() -> InstructionPacket {
    // Goal positions around the centre, a few with FF FF FD patterns to stuff.
    let values: Vec<(u8, u32)> = (1..=16u8)
        .map(|id| {
            (
                id,
                if id % 5 == 0 {
                    0xFDFF_FF00
                } else {
                    1800 + 30 * u32::from(id)
                },
            )
        })
        .collect();
    InstructionPacket {
        id: BROADCAST_ID,
        instruction: Instruction::sync_write_u32(GOAL_POSITION, &values),
    }
}

fn status_stream() -> Vec<u8> {
    let mut out = Vec::new();
    for id in 1..=16u8 {
        StatusPacket {
            id,
            error: StatusError::OK,
            params: (1900 + 17 * i32::from(id)).to_le_bytes().to_vec(),
        }
        .encode_into(&mut out)
        .unwrap();
    }
    out
}

fn codec(c: &mut Criterion) {
    let mut g = c.benchmark_group("dynamixel");
    let packet = sync_write();
    let encoded = packet.encode().unwrap();
    g.throughput(Throughput::Bytes(encoded.len() as u64));
    g.bench_function("encode_sync_write_16", |b| {
        let mut buf = Vec::with_capacity(256);
        b.iter(|| {
            buf.clear();
            black_box(&packet).encode_into(&mut buf).unwrap();
            black_box(buf.len())
        })
    });
    g.bench_function("decode_sync_write_16", |b| {
        let mut d = Decoder::new();
        b.iter(|| {
            d.push(black_box(&encoded));
            black_box(d.next_packet().unwrap().unwrap())
        })
    });

    let stream = status_stream();
    g.throughput(Throughput::Bytes(stream.len() as u64));
    g.bench_function("decode_status_stream_16", |b| {
        let mut d = Decoder::new();
        b.iter(|| {
            d.push(black_box(&stream));
            let mut n = 0;
            while let Some(p) = d.next_packet() {
                black_box(p.unwrap());
                n += 1;
            }
            assert_eq!(n, 16);
        })
    });
    g.bench_function("encode_status_stream_16", |b| {
        let replies: Vec<StatusPacket> = (1..=16u8)
            .map(|id| StatusPacket {
                id,
                error: StatusError::OK,
                params: (1900 + 17 * i32::from(id)).to_le_bytes().to_vec(),
            })
            .collect();
        let mut buf = Vec::with_capacity(512);
        b.iter(|| {
            buf.clear();
            for r in black_box(&replies) {
                r.encode_into(&mut buf).unwrap();
            }
            black_box(buf.len())
        })
    });
    g.finish();
}

criterion_group!(benches, codec);
criterion_main!(benches);
