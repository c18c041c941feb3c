//! Byte stuffing: every `FF FF FD` inside a packet's instruction, error and parameter
//! bytes gets an extra `FD`, so that the header can never occur inside a packet.

/// Appends bytes to a packet under construction, inserting the stuffing `FD` after every
/// `FF FF FD` of the raw data.
pub(crate) struct Stuffer<'a> {
    out: &'a mut Vec<u8>,
    /// The last two raw (unstuffed) bytes.
    window: [u8; 2],
}

impl<'a> Stuffer<'a> {
    pub(crate) fn new(out: &'a mut Vec<u8>) -> Self {
        Stuffer {
            out,
            window: [0, 0],
        }
    }

    pub(crate) fn push(&mut self, b: u8) {
        self.out.push(b);
        if b == 0xFD && self.window == [0xFF, 0xFF] {
            self.out.push(0xFD);
        }
        self.window = [self.window[1], b];
    }

    pub(crate) fn extend(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.push(b);
        }
    }
}

/// Byte stuffing of an instruction/error/parameter area: every `FF FF FD` is followed by
/// an extra `FD`. Patterns are found in the raw bytes only, so `FF FF FD FD` becomes
/// `FF FF FD FD FD`. The bytes before the area (LEN) and after it (CRC) are not part of it.
pub fn stuff(raw: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(raw.len() + raw.len() / 3);
    Stuffer::new(&mut out).extend(raw);
    out
}

/// Byte stuffing that [`unstuff`] cannot undo.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("byte stuffing broken: FF FF FD not followed by the stuffing FD at offset {offset}")]
pub struct StuffingError {
    /// Offset in the stuffed bytes where the stuffing `FD` was due.
    pub offset: usize,
}

/// Undoes [`stuff`]: removes the `FD` that must follow every `FF FF FD`. A missing one
/// (which a conforming sender never produces) is an error, so that
/// `stuff(&unstuff(s)?) == s` always holds.
pub fn unstuff(stuffed: &[u8]) -> Result<Vec<u8>, StuffingError> {
    let mut out = Vec::with_capacity(stuffed.len());
    unstuff_into(stuffed, &mut out)?;
    Ok(out)
}

/// [`unstuff`] into `out` (cleared first), so that a decoder can reuse its buffer.
pub(crate) fn unstuff_into(stuffed: &[u8], out: &mut Vec<u8>) -> Result<(), StuffingError> {
    out.clear();
    let mut window = [0u8, 0u8];
    let mut i = 0;
    while i < stuffed.len() {
        let b = stuffed[i];
        out.push(b);
        i += 1;
        if b == 0xFD && window == [0xFF, 0xFF] {
            if stuffed.get(i) != Some(&0xFD) {
                return Err(StuffingError { offset: i });
            }
            i += 1;
        }
        window = [window[1], b];
    }
    Ok(())
}
