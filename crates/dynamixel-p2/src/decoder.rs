//! The streaming decoder: packets reassembled from an arbitrary byte stream, with
//! resynchronisation on the next header after any error.

use crate::error::DecodeError;
use crate::frame::{HEADER, PREFIX};
use crate::packet::{check_prefix, decode_frame, Packet};

/// Position of the first header in `bytes`.
fn find_header(bytes: &[u8]) -> Option<usize> {
    let mut from = 0;
    while let Some(i) = bytes[from..].iter().position(|&b| b == 0xFF) {
        let at = from + i;
        if bytes.len() - at < 4 {
            return None;
        }
        if bytes[at..at + 4] == HEADER {
            return Some(at);
        }
        from = at + 1;
    }
    None
}

/// Length of the longest suffix of `bytes` that is a proper prefix of the header.
fn partial_header_len(bytes: &[u8]) -> usize {
    (1..=3)
        .rev()
        .find(|&n| bytes.ends_with(&HEADER[..n]))
        .unwrap_or(0)
}

/// A streaming decoder: [`push`](Decoder::push) bytes as they arrive, then call
/// [`next_packet`](Decoder::next_packet) until it returns `None`.
///
/// It skips bytes until a header, waits for the whole packet, checks ID, LEN
/// (3..=[`MAX_LEN`](crate::MAX_LEN)) and CRC, unstuffs and parses. After a framing error
/// (reserved ID, bad LEN, bad CRC) it skips one byte and searches for the next header; a
/// packet whose stuffed area contains a new header is reported [`DecodeError::Truncated`]
/// at once and decoding resumes at that header, so a cut-off packet does not swallow the
/// next one.
/// A packet with a good CRC but unknown or malformed contents is consumed whole.
///
/// Every `Some` consumes at least one byte, so draining terminates; after draining,
/// at most `7 + MAX_LEN` bytes (an incomplete packet) stay buffered.
#[derive(Debug, Default, Clone)]
pub struct Decoder {
    buf: Vec<u8>,
    /// Start of the unconsumed bytes in `buf`.
    pos: usize,
    /// Relative to `pos`: header positions before this were already searched for in the
    /// stuffed area of the packet at `pos` (0: nothing searched yet).
    scanned: usize,
    /// Unstuffing buffer.
    scratch: Vec<u8>,
    discarded: u64,
}

impl Decoder {
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        if self.pos > 0 {
            self.buf.drain(..self.pos);
            self.pos = 0;
        }
        self.buf.extend_from_slice(bytes);
    }

    /// Bytes received and not yet consumed.
    pub fn buffered(&self) -> usize {
        self.buf.len() - self.pos
    }

    /// Bytes skipped so far as not part of any decoded packet (garbage before headers,
    /// and the bytes skipped to resynchronise after errors).
    pub fn discarded(&self) -> u64 {
        self.discarded
    }

    /// Drops everything buffered (e.g. after a bus timeout).
    pub fn clear(&mut self) {
        self.discarded += self.buffered() as u64;
        self.buf.clear();
        self.pos = 0;
        self.scanned = 0;
    }

    fn skip(&mut self, n: usize) {
        self.pos += n;
        self.discarded += n as u64;
        self.scanned = 0;
    }

    /// The next packet or error, or `None` if more bytes are needed.
    pub fn next_packet(&mut self) -> Option<Result<Packet, DecodeError>> {
        let avail = &self.buf[self.pos..];
        match find_header(avail) {
            Some(0) => {}
            Some(at) => self.skip(at),
            None => {
                let drop = avail.len() - partial_header_len(avail);
                self.skip(drop);
                return None;
            }
        }
        let avail = &self.buf[self.pos..];
        if avail.len() < PREFIX {
            return None;
        }
        let (id, length) = match check_prefix(avail) {
            Ok(v) => v,
            Err(e) => {
                self.skip(1);
                return Some(Err(e));
            }
        };
        let total = PREFIX + usize::from(length);
        // A header lying wholly within the stuffed area means this packet was cut off.
        let area_end = avail.len().min(total - 2);
        let from = self.scanned.max(PREFIX);
        if from < area_end {
            if let Some(at) = find_header(&avail[from..area_end]) {
                let received = from + at;
                self.skip(received);
                return Some(Err(DecodeError::Truncated {
                    id,
                    length,
                    received,
                }));
            }
            self.scanned = from.max(area_end.saturating_sub(3));
        }
        if avail.len() < total {
            return None;
        }
        let result = decode_frame(&avail[..total], &mut self.scratch);
        if matches!(result, Err(DecodeError::BadCrc { .. })) {
            self.skip(1);
        } else {
            self.pos += total;
            self.scanned = 0;
        }
        Some(result)
    }
}
