//! Little-endian OMG CDR (XCDR1, as ROS 2 writes it), the few types ROS 2 messages need.
//!
//! A payload is the 4-byte encapsulation header `00 01 00 00` (CDR_LE) followed by the body. Each primitive
//! is aligned to its own size, counted from the start of the body (just after the header). A string is a
//! `u32` length that counts the terminating NUL, the bytes, then the NUL. A sequence is a `u32` element
//! count followed by the elements, each aligned as a primitive.

/// Encapsulation header of little-endian plain CDR.
pub const ENCAPSULATION_CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Builds one CDR payload, header included.
#[derive(Debug)]
pub struct CdrWriter {
    buf: Vec<u8>,
}

impl Default for CdrWriter {
    fn default() -> CdrWriter {
        CdrWriter::with_capacity(0)
    }
}

impl CdrWriter {
    /// A writer holding only the encapsulation header, with room for `body_bytes` more.
    pub fn with_capacity(body_bytes: usize) -> CdrWriter {
        let mut buf = Vec::with_capacity(ENCAPSULATION_CDR_LE.len() + body_bytes);
        buf.extend_from_slice(&ENCAPSULATION_CDR_LE);
        CdrWriter { buf }
    }

    /// Pads with zeros so that the body length is a multiple of `alignment`.
    fn align(&mut self, alignment: usize) {
        let body_len = self.buf.len() - ENCAPSULATION_CDR_LE.len();
        let padding = (alignment - body_len % alignment) % alignment;
        self.buf.resize(self.buf.len() + padding, 0);
    }

    /// `uint8`.
    pub fn u8(&mut self, value: u8) {
        self.buf.push(value);
    }

    /// `int32`.
    pub fn i32(&mut self, value: i32) {
        self.align(4);
        self.buf.extend_from_slice(&value.to_le_bytes());
    }

    /// `uint32`.
    pub fn u32(&mut self, value: u32) {
        self.align(4);
        self.buf.extend_from_slice(&value.to_le_bytes());
    }

    /// `float64`.
    pub fn f64(&mut self, value: f64) {
        self.align(8);
        self.buf.extend_from_slice(&value.to_le_bytes());
    }

    /// A sequence or string length; saturates at `u32::MAX` (a message that large cannot be logged anyway).
    fn len(&mut self, len: usize) {
        self.u32(u32::try_from(len).unwrap_or(u32::MAX));
    }

    /// `string`: length with NUL, bytes, NUL.
    pub fn string(&mut self, value: &str) {
        self.len(value.len() + 1);
        self.buf.extend_from_slice(value.as_bytes());
        self.buf.push(0);
    }

    /// `uint8[]`.
    pub fn u8_seq(&mut self, values: &[u8]) {
        self.len(values.len());
        self.buf.extend_from_slice(values);
    }

    /// `uint8[]` holding `f32` values as little-endian bytes (a `32FC1` image's data).
    pub fn f32_as_u8_seq(&mut self, values: &[f32]) {
        self.len(values.len() * 4);
        self.buf.reserve(values.len() * 4);
        for value in values {
            self.buf.extend_from_slice(&value.to_le_bytes());
        }
    }

    /// `float64[]`.
    pub fn f64_seq(&mut self, values: &[f64]) {
        self.len(values.len());
        if !values.is_empty() {
            self.align(8);
        }
        for value in values {
            self.buf.extend_from_slice(&value.to_le_bytes());
        }
    }

    /// `string[]`.
    pub fn string_seq<S: AsRef<str>>(&mut self, values: &[S]) {
        self.len(values.len());
        for value in values {
            self.string(value.as_ref());
        }
    }

    /// The payload, header included.
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }
}

/// What went wrong reading a CDR payload.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CdrError {
    /// The payload does not start with `00 01 00 00`.
    #[error("not little-endian CDR: encapsulation header {0:02x?}")]
    Encapsulation(Vec<u8>),
    /// The payload ended inside a value.
    #[error("CDR payload ends at byte {len}, needed {needed} bytes at body offset {at}")]
    Eof {
        /// Body offset of the read.
        at: usize,
        /// Bytes needed.
        needed: usize,
        /// Body length.
        len: usize,
    },
    /// A string is not NUL-terminated UTF-8.
    #[error("bad CDR string at body offset {0}")]
    BadString(usize),
}

/// Reads a little-endian CDR payload written by [`CdrWriter`] (or by ROS 2).
#[derive(Debug)]
pub struct CdrReader<'a> {
    body: &'a [u8],
    pos: usize,
}

impl<'a> CdrReader<'a> {
    /// Checks the encapsulation header and starts at the body.
    pub fn new(payload: &'a [u8]) -> Result<CdrReader<'a>, CdrError> {
        match payload.split_at_checked(ENCAPSULATION_CDR_LE.len()) {
            Some((header, body)) if header == ENCAPSULATION_CDR_LE => {
                Ok(CdrReader { body, pos: 0 })
            }
            _ => Err(CdrError::Encapsulation(
                payload.iter().take(4).copied().collect(),
            )),
        }
    }

    fn align(&mut self, alignment: usize) {
        self.pos += (alignment - self.pos % alignment) % alignment;
    }

    fn take(&mut self, needed: usize) -> Result<&'a [u8], CdrError> {
        let end = self
            .pos
            .checked_add(needed)
            .filter(|&end| end <= self.body.len());
        let Some(end) = end else {
            return Err(CdrError::Eof {
                at: self.pos,
                needed,
                len: self.body.len(),
            });
        };
        let bytes = &self.body[self.pos..end];
        self.pos = end;
        Ok(bytes)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], CdrError> {
        self.align(N);
        let at = self.pos;
        let bytes = self.take(N)?;
        bytes.try_into().map_err(|_| CdrError::Eof {
            at,
            needed: N,
            len: self.body.len(),
        })
    }

    /// `uint8`.
    pub fn u8(&mut self) -> Result<u8, CdrError> {
        Ok(self.take(1)?[0])
    }

    /// `int32`.
    pub fn i32(&mut self) -> Result<i32, CdrError> {
        Ok(i32::from_le_bytes(self.array()?))
    }

    /// `uint32`.
    pub fn u32(&mut self) -> Result<u32, CdrError> {
        Ok(u32::from_le_bytes(self.array()?))
    }

    /// `float64`.
    pub fn f64(&mut self) -> Result<f64, CdrError> {
        Ok(f64::from_le_bytes(self.array()?))
    }

    /// `string`.
    pub fn string(&mut self) -> Result<String, CdrError> {
        let len = self.u32()? as usize;
        let at = self.pos;
        let bytes = self.take(len)?;
        match bytes.split_last() {
            Some((0, text)) => {
                String::from_utf8(text.to_vec()).map_err(|_| CdrError::BadString(at))
            }
            _ => Err(CdrError::BadString(at)),
        }
    }

    /// `uint8[]`.
    pub fn u8_seq(&mut self) -> Result<&'a [u8], CdrError> {
        let len = self.u32()? as usize;
        self.take(len)
    }

    /// `float64[]`.
    pub fn f64_seq(&mut self) -> Result<Vec<f64>, CdrError> {
        let len = self.u32()? as usize;
        (0..len).map(|_| self.f64()).collect()
    }

    /// `string[]`.
    pub fn string_seq(&mut self) -> Result<Vec<String>, CdrError> {
        let len = self.u32()? as usize;
        (0..len).map(|_| self.string()).collect()
    }

    /// Body bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.body.len().saturating_sub(self.pos)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `std_msgs/Header { stamp: {sec: 1, nanosec: 2}, frame_id: "ab" }` then a `float64[] [1.5]`, by hand.
    #[test]
    fn header_and_f64_seq_match_hand_computed_bytes() {
        let mut w = CdrWriter::default();
        w.i32(1);
        w.u32(2);
        w.string("ab");
        w.f64_seq(&[1.5]);
        w.u8(7);
        w.u32(9);
        #[rustfmt::skip]
        let expected: Vec<u8> = vec![
            0x00, 0x01, 0x00, 0x00,             // encapsulation: CDR_LE
            1, 0, 0, 0,                         // body 0: sec
            2, 0, 0, 0,                         // body 4: nanosec
            3, 0, 0, 0, b'a', b'b', 0,          // body 8: frame_id, length 3 with the NUL
            0,                                  // body 15: pad to 16
            1, 0, 0, 0,                         // body 16: sequence count
            0, 0, 0, 0,                         // body 20: pad to 24 for the f64
            0, 0, 0, 0, 0, 0, 0xf8, 0x3f,       // body 24: 1.5
            7,                                  // body 32: u8
            0, 0, 0,                            // body 33: pad to 36
            9, 0, 0, 0,                         // body 36: u32
        ];
        assert_eq!(w.into_bytes(), expected);
    }

    #[test]
    fn reader_round_trips_writer() {
        let mut w = CdrWriter::default();
        w.string("camera");
        w.u8(1);
        w.f64_seq(&[0.25, -3.0]);
        w.string_seq(&["FL_hip", "x"]);
        w.f32_as_u8_seq(&[1.0, 2.5]);
        let bytes = w.into_bytes();
        let mut r = CdrReader::new(&bytes).unwrap();
        assert_eq!(r.string().unwrap(), "camera");
        assert_eq!(r.u8().unwrap(), 1);
        assert_eq!(r.f64_seq().unwrap(), vec![0.25, -3.0]);
        assert_eq!(
            r.string_seq().unwrap(),
            vec!["FL_hip".to_string(), "x".to_string()]
        );
        let data = r.u8_seq().unwrap();
        assert_eq!(data.len(), 8);
        assert_eq!(f32::from_le_bytes(data[4..8].try_into().unwrap()), 2.5);
        assert_eq!(r.remaining(), 0);
        assert!(r.u32().is_err());
    }

    #[test]
    fn reader_rejects_big_endian_and_unterminated_strings() {
        assert!(CdrReader::new(&[0, 0, 0, 0]).is_err());
        let mut r = CdrReader::new(&[0, 1, 0, 0, 2, 0, 0, 0, b'a', b'b']).unwrap();
        assert_eq!(r.string(), Err(CdrError::BadString(4)));
    }
}
