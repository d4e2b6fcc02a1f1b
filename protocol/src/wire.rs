//! Little-endian field readers and writers that never panic.

use crate::DecodeError;

/// Checks that `data` is exactly `len` bytes: the length of a layout its first byte selected.
pub(crate) fn exact_len(data: &[u8], len: u8) -> Result<(), DecodeError> {
    if data.len() == usize::from(len) {
        Ok(())
    } else {
        Err(DecodeError::BadLength { min: len, max: len, got: data.len() })
    }
}

/// Reads fields in order from a payload whose length was already checked.
pub(crate) struct Reader<'a> {
    data: &'a [u8],
}

impl<'a> Reader<'a> {
    /// A reader over `data`, which must be `min..=max` bytes long.
    pub fn new(data: &'a [u8], min: u8, max: u8) -> Result<Self, DecodeError> {
        if data.len() < usize::from(min) || data.len() > usize::from(max) {
            return Err(DecodeError::BadLength { min, max, got: data.len() });
        }
        Ok(Self { data })
    }

    fn take<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        let (head, rest) = self.data.split_first_chunk::<N>().ok_or(DecodeError::BadLength {
            min: N as u8,
            max: N as u8,
            got: self.data.len(),
        })?;
        self.data = rest;
        Ok(*head)
    }

    pub fn u8(&mut self) -> Result<u8, DecodeError> {
        self.take::<1>().map(|[b]| b)
    }

    /// `N` bytes as they are.
    pub fn array<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        self.take()
    }

    pub fn u16(&mut self) -> Result<u16, DecodeError> {
        self.take().map(u16::from_le_bytes)
    }

    pub fn i16(&mut self) -> Result<i16, DecodeError> {
        self.take().map(i16::from_le_bytes)
    }

    pub fn u32(&mut self) -> Result<u32, DecodeError> {
        self.take().map(u32::from_le_bytes)
    }

    pub fn i32(&mut self) -> Result<i32, DecodeError> {
        self.take().map(i32::from_le_bytes)
    }

    /// A finite little-endian f32.
    pub fn f32(&mut self) -> Result<f32, DecodeError> {
        let v = f32::from_le_bytes(self.take()?);
        if v.is_finite() { Ok(v) } else { Err(DecodeError::NotFinite) }
    }

    /// A byte that must be zero.
    pub fn reserved(&mut self) -> Result<(), DecodeError> {
        if self.u8()? == 0 { Ok(()) } else { Err(DecodeError::Reserved) }
    }

    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.data.len()
    }

    /// Whatever is left.
    pub fn rest(self) -> &'a [u8] {
        self.data
    }
}

/// Appends fields to a payload buffer of `CAP` bytes.
pub(crate) struct Writer<const CAP: usize> {
    buf: [u8; CAP],
    len: usize,
}

impl<const CAP: usize> Writer<CAP> {
    pub fn new() -> Self {
        Self { buf: [0; CAP], len: 0 }
    }

    /// Appends `bytes`. Layouts are fixed and fit their frame, so running out of room is a bug in the
    /// layout, caught by the round-trip tests; the bytes are dropped rather than panicking.
    pub fn bytes(&mut self, bytes: &[u8]) -> &mut Self {
        if let Some(dst) = self.buf.get_mut(self.len..self.len + bytes.len()) {
            dst.copy_from_slice(bytes);
            self.len += bytes.len();
        }
        self
    }

    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.bytes(&[v])
    }

    pub fn u16(&mut self, v: u16) -> &mut Self {
        self.bytes(&v.to_le_bytes())
    }

    pub fn i16(&mut self, v: i16) -> &mut Self {
        self.bytes(&v.to_le_bytes())
    }

    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.bytes(&v.to_le_bytes())
    }

    pub fn i32(&mut self, v: i32) -> &mut Self {
        self.bytes(&v.to_le_bytes())
    }

    pub fn f32(&mut self, v: f32) -> &mut Self {
        self.bytes(&v.to_le_bytes())
    }

    /// The frame with identifier `id` carrying what was written.
    pub fn into_frame(self, id: crate::CanId) -> crate::Frame<CAP> {
        crate::Frame::from_parts(id, self.len as u8, self.buf)
    }
}
