//! `--dry-run`: a link that prints every packet it sends, as hex, before passing it on.

use std::io::Write as _;

use super::Link;

/// A link that prints every packet sent, as hex, before passing it on (`--dry-run`).
pub struct DryRunLink<L> {
    pub inner: L,
    pub out: Box<dyn std::io::Write + Send>,
}

impl<L: Link> Link for DryRunLink<L> {
    fn send(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        let hex: Vec<String> = bytes.iter().map(|b| format!("{b:02X}")).collect();
        // A closed stdout must not stop the robot: the packets still go out.
        let _ = writeln!(self.out, "{}", hex.join(" "));
        self.inner.send(bytes)
    }

    fn receive(&mut self, buf: &mut [u8], timeout: std::time::Duration) -> std::io::Result<usize> {
        self.inner.receive(buf, timeout)
    }
}
