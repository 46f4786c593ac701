//! A plain CDR writer (XCDR1, little endian), the serialisation ROS 2 uses
//! on the wire with rmw_fastrtps and rosbag2 stores in MCAP (`cdr`).
//!
//! Layout (OMG CDR 1 as Fast-CDR writes it for ROS 2): a 4-byte encapsulation
//! header `00 01 00 00` (CDR_LE, options 0); every primitive aligned to its
//! own size, counted from the byte after the header (so `float64` to 8, not
//! XCDR2's 4); a string as `u32` length including the NUL, the bytes, the
//! NUL; a sequence (`T[]`) as a `u32` count and the elements; a fixed array
//! (`T[3]`) as the elements alone; a nested message as its fields in order,
//! with no alignment or padding of its own.

use super::Ros2Error;

/// The encapsulation header: representation CDR_LE (`0x0001`, big-endian
/// on the wire), options `0x0000`.
pub const ENCAPSULATION_CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Writes one CDR message into a buffer that is kept between messages
/// ([`reset`](Self::reset) clears it without freeing).
#[derive(Clone, Debug)]
pub struct CdrWriter {
    buf: Vec<u8>,
}

impl Default for CdrWriter {
    fn default() -> Self {
        Self::new()
    }
}

/// A value that serialises itself as CDR: a message or a nested type.
pub trait Encode {
    /// Appends `self`'s fields to `w`, in definition order.
    fn encode(&self, w: &mut CdrWriter) -> Result<(), Ros2Error>;
}

/// A CDR length (`u32`) for `len`, or [`Ros2Error::TooLong`].
fn length(len: usize, what: &'static str) -> Result<u32, Ros2Error> {
    u32::try_from(len).map_err(|_| Ros2Error::TooLong { what, len })
}

impl CdrWriter {
    /// An empty message: the encapsulation header alone.
    pub fn new() -> Self {
        let mut buf = Vec::with_capacity(256);
        buf.extend_from_slice(&ENCAPSULATION_CDR_LE);
        Self { buf }
    }

    /// Starts the next message in the same buffer.
    pub fn reset(&mut self) {
        self.buf.clear();
        self.buf.extend_from_slice(&ENCAPSULATION_CDR_LE);
    }

    /// The message so far, header included.
    pub fn as_bytes(&self) -> &[u8] {
        &self.buf
    }

    /// The message, header included.
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }

    /// Zero padding up to a multiple of `n` bytes after the header.
    fn align(&mut self, n: usize) {
        let pos = self.buf.len() - ENCAPSULATION_CDR_LE.len();
        let pad = (n - pos % n) % n;
        self.buf.resize(self.buf.len() + pad, 0);
    }

    /// A primitive of `N` bytes (little endian), aligned to `N`.
    fn prim<const N: usize>(&mut self, le_bytes: [u8; N]) {
        self.align(N);
        self.buf.extend_from_slice(&le_bytes);
    }

    /// `bool`: one byte, 0 or 1.
    pub fn bool(&mut self, v: bool) {
        self.buf.push(u8::from(v));
    }

    /// `uint8` / `byte`.
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }

    /// `int32`.
    pub fn i32(&mut self, v: i32) {
        self.prim(v.to_le_bytes());
    }

    /// `uint32`.
    pub fn u32(&mut self, v: u32) {
        self.prim(v.to_le_bytes());
    }

    /// `uint64`.
    pub fn u64(&mut self, v: u64) {
        self.prim(v.to_le_bytes());
    }

    /// `float32`.
    pub fn f32(&mut self, v: f32) {
        self.prim(v.to_le_bytes());
    }

    /// `float64`.
    pub fn f64(&mut self, v: f64) {
        self.prim(v.to_le_bytes());
    }

    /// `string`: `u32` length counting the NUL, the UTF-8 bytes, a NUL.
    pub fn string(&mut self, s: &str) -> Result<(), Ros2Error> {
        let n = length(s.len() + 1, "string")?;
        self.u32(n);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
        Ok(())
    }

    /// The `u32` element count that starts a sequence (`T[]`).
    pub fn seq_len(&mut self, len: usize) -> Result<(), Ros2Error> {
        let n = length(len, "sequence")?;
        self.u32(n);
        Ok(())
    }

    /// A sequence of messages (`pkg/Type[]`).
    pub fn seq<T: Encode>(&mut self, items: &[T]) -> Result<(), Ros2Error> {
        self.seq_len(items.len())?;
        items.iter().try_for_each(|item| item.encode(self))
    }

    /// `string[]`.
    pub fn string_seq(&mut self, items: &[String]) -> Result<(), Ros2Error> {
        self.seq_len(items.len())?;
        items.iter().try_for_each(|s| self.string(s))
    }

    /// `float64[]`.
    pub fn f64_seq(&mut self, items: &[f64]) -> Result<(), Ros2Error> {
        self.seq_len(items.len())?;
        items.iter().for_each(|&v| self.f64(v));
        Ok(())
    }

    /// `uint32[]`.
    pub fn u32_seq(&mut self, items: &[u32]) -> Result<(), Ros2Error> {
        self.seq_len(items.len())?;
        items.iter().for_each(|&v| self.u32(v));
        Ok(())
    }

    /// `uint8[]`: the count, then the bytes as they are.
    pub fn bytes_seq(&mut self, bytes: &[u8]) -> Result<(), Ros2Error> {
        self.seq_len(bytes.len())?;
        self.buf.extend_from_slice(bytes);
        Ok(())
    }

    /// `float32[N]`: a fixed array, no count.
    pub fn f32_array(&mut self, items: &[f32]) {
        items.iter().for_each(|&v| self.f32(v));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_alone() {
        assert_eq!(CdrWriter::new().as_bytes(), &[0, 1, 0, 0]);
        let mut w = CdrWriter::new();
        w.u32(7);
        w.reset();
        assert_eq!(w.as_bytes(), &[0, 1, 0, 0]);
    }

    #[test]
    fn alignment_counts_from_after_the_header() {
        let mut w = CdrWriter::new();
        w.u8(0xaa); // at 0
        w.u32(1); // pad 1..4, at 4
        w.f64(1.0); // at 8, no pad
        w.bool(true); // at 16
        w.f64(-2.0); // pad 17..24, at 24
        let mut want = vec![0, 1, 0, 0, 0xaa, 0, 0, 0, 1, 0, 0, 0];
        want.extend_from_slice(&1.0f64.to_le_bytes());
        want.extend_from_slice(&[1, 0, 0, 0, 0, 0, 0, 0]);
        want.extend_from_slice(&(-2.0f64).to_le_bytes());
        assert_eq!(w.as_bytes(), &want[..]);
    }

    #[test]
    fn float64_after_uint32_is_padded_to_8() {
        let mut w = CdrWriter::new();
        w.u32(3);
        w.f64(0.5);
        let mut want = vec![0, 1, 0, 0, 3, 0, 0, 0, 0, 0, 0, 0];
        want.extend_from_slice(&0.5f64.to_le_bytes());
        assert_eq!(w.as_bytes(), &want[..]);
    }

    #[test]
    fn strings_count_their_nul_and_are_not_padded() {
        let mut w = CdrWriter::new();
        w.string("ab").unwrap();
        w.string("").unwrap(); // pads 7..8: the length is a u32
        w.u8(9); // right after the empty string's NUL, no pad
        assert_eq!(
            w.as_bytes(),
            &[0, 1, 0, 0, 3, 0, 0, 0, b'a', b'b', 0, 0, 1, 0, 0, 0, 0, 9]
        );
    }

    #[test]
    fn sequences_and_arrays() {
        let mut w = CdrWriter::new();
        w.f64_seq(&[]).unwrap();
        w.bytes_seq(&[1, 2, 3]).unwrap();
        w.f32_array(&[1.0, 2.0]); // pad 11..12, no count
        w.string_seq(&["x".to_string()]).unwrap();
        let mut want = vec![0, 1, 0, 0, 0, 0, 0, 0, 3, 0, 0, 0, 1, 2, 3, 0];
        want.extend_from_slice(&1.0f32.to_le_bytes());
        want.extend_from_slice(&2.0f32.to_le_bytes());
        want.extend_from_slice(&[1, 0, 0, 0, 2, 0, 0, 0, b'x', 0]);
        assert_eq!(w.as_bytes(), &want[..]);
    }
}
