//! Arbitrary bytes into the Dynamixel stream decoder (in chunks whose sizes come from the
//! input) and the one-shot decoder: no panic, no endless loop, bounded buffer, and every
//! packet decoded re-encodes to a packet that decodes to itself.

#![no_main]

use dynamixel_p2::{Decoder, Packet, MAX_LEN};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&chunk, bytes)) = data.split_first() else {
        return;
    };
    let chunk = usize::from(chunk).max(1);
    let mut d = Decoder::new();
    let mut results = 0usize;
    for c in bytes.chunks(chunk) {
        d.push(c);
        while let Some(r) = d.next_packet() {
            results += 1;
            assert!(results <= bytes.len(), "more results than bytes");
            if let Ok(p) = r {
                let enc = p.encode().expect("a decoded packet re-encodes");
                assert_eq!(Packet::decode(&enc).unwrap(), p);
            }
        }
        assert!(d.buffered() <= 7 + usize::from(MAX_LEN));
    }
    if let Ok(p) = Packet::decode(bytes) {
        assert_eq!(p.encode().unwrap(), bytes);
    }
});
