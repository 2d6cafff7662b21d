//! Bits in, bits out: the packing under [`super`]'s fields. Least significant bit first, bytes
//! in order, the last byte padded with zero bits.

/// Appends fields of any width to a byte vector.
#[derive(Debug, Default)]
pub(super) struct BitWriter {
    bytes: Vec<u8>,
    /// Bits not yet written out, the oldest lowest.
    pending: u64,
    pending_bits: u32,
}

impl BitWriter {
    /// A writer appending to `bytes`.
    pub(super) fn new(bytes: Vec<u8>) -> Self {
        Self {
            bytes,
            pending: 0,
            pending_bits: 0,
        }
    }

    /// Writes the low `bits` bits of `value` (`bits` ≤ 32).
    pub(super) fn put(&mut self, value: u32, bits: u32) {
        debug_assert!(bits <= 32);
        let mask = if bits == 32 {
            u32::MAX
        } else {
            (1 << bits) - 1
        };
        self.pending |= u64::from(value & mask) << self.pending_bits;
        self.pending_bits += bits;
        while self.pending_bits >= 8 {
            self.bytes.push(self.pending as u8);
            self.pending >>= 8;
            self.pending_bits -= 8;
        }
    }

    /// Writes one bit.
    pub(super) fn flag(&mut self, on: bool) {
        self.put(u32::from(on), 1);
    }

    /// Writes `value` as a signed field of `bits` bits (two's complement); the caller keeps it
    /// in range.
    pub(super) fn signed(&mut self, value: i32, bits: u32) {
        self.put(value as u32, bits);
    }

    /// Writes `value` in groups of seven bits, each with a "more follows" bit (LEB128).
    pub(super) fn varint(&mut self, mut value: u64) {
        loop {
            let group = (value & 0x7f) as u32;
            value >>= 7;
            if value == 0 {
                self.put(group, 8);
                return;
            }
            self.put(group | 0x80, 8);
        }
    }

    /// The bytes, the last one padded with zeros.
    pub(super) fn finish(mut self) -> Vec<u8> {
        if self.pending_bits > 0 {
            self.bytes.push(self.pending as u8);
        }
        self.bytes
    }
}

/// Why bits could not be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum BitError {
    /// The bytes ended inside a field.
    Ended,
    /// A varint is longer than any 64-bit number.
    LongVarint,
}

/// Reads fields back from a byte slice.
#[derive(Debug)]
pub(super) struct BitReader<'a> {
    bytes: &'a [u8],
    /// The next bit to read, counted from the slice's start.
    at_bit: usize,
}

impl<'a> BitReader<'a> {
    /// A reader at the start of `bytes`.
    pub(super) fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, at_bit: 0 }
    }

    /// Reads an unsigned field of `bits` bits (`bits` ≤ 32).
    pub(super) fn get(&mut self, bits: u32) -> Result<u32, BitError> {
        debug_assert!(bits <= 32);
        let end = self.at_bit + bits as usize;
        if end > self.bytes.len() * 8 {
            return Err(BitError::Ended);
        }
        let mut value = 0u64;
        let mut got = 0u32;
        while got < bits {
            let byte = self.bytes[self.at_bit / 8];
            let offset = (self.at_bit % 8) as u32;
            let take = (8 - offset).min(bits - got);
            let part = (u64::from(byte) >> offset) & ((1 << take) - 1);
            value |= part << got;
            got += take;
            self.at_bit += take as usize;
        }
        Ok(value as u32)
    }

    /// Reads one bit.
    pub(super) fn flag(&mut self) -> Result<bool, BitError> {
        Ok(self.get(1)? == 1)
    }

    /// Reads a signed field of `bits` bits (two's complement).
    pub(super) fn signed(&mut self, bits: u32) -> Result<i32, BitError> {
        let raw = self.get(bits)?;
        let shift = 32 - bits;
        Ok(((raw << shift) as i32) >> shift)
    }

    /// Reads a LEB128 varint of at most ten groups.
    pub(super) fn varint(&mut self) -> Result<u64, BitError> {
        let mut value = 0u64;
        for group in 0..10 {
            let byte = self.get(8)?;
            let payload = u64::from(byte & 0x7f);
            // The tenth group holds the 64th bit only.
            if group == 9 && payload > 1 {
                return Err(BitError::LongVarint);
            }
            value |= payload << (7 * group);
            if byte & 0x80 == 0 {
                return Ok(value);
            }
        }
        Err(BitError::LongVarint)
    }

    /// Whole bytes left after the current one, and whether the rest of the current byte is zero.
    pub(super) fn rest(&self) -> (usize, bool) {
        let whole = self.at_bit.div_ceil(8);
        let padding_zero = match self.at_bit % 8 {
            0 => true,
            offset => self.bytes[self.at_bit / 8] >> offset == 0,
        };
        (self.bytes.len() - whole, padding_zero)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_of_every_width_read_back() {
        // A fixed pattern's top `bits` bits, as a `bits`-bit number.
        let sample = |bits: u32| 0xdead_beef_u32 >> (32 - bits);
        let mut writer = BitWriter::new(Vec::new());
        for bits in 1..=32u32 {
            let value = sample(bits);
            writer.put(value, bits);
            writer.signed(-(bits as i32) / 2, bits.max(2));
        }
        for value in [0, 1, 127, 128, 300, u64::from(u32::MAX), u64::MAX] {
            writer.varint(value);
        }
        let bytes = writer.finish();
        let mut reader = BitReader::new(&bytes);
        for bits in 1..=32u32 {
            assert_eq!(reader.get(bits), Ok(sample(bits)), "{bits} bits");
            assert_eq!(reader.signed(bits.max(2)), Ok(-(bits as i32) / 2));
        }
        for value in [0, 1, 127, 128, 300, u64::from(u32::MAX), u64::MAX] {
            assert_eq!(reader.varint(), Ok(value));
        }
        assert_eq!(reader.rest(), (0, true));
        assert_eq!(reader.get(8), Err(BitError::Ended));
    }

    #[test]
    fn an_endless_varint_is_refused() {
        let bytes = [0xff; 11];
        assert_eq!(BitReader::new(&bytes).varint(), Err(BitError::LongVarint));
        let too_big = [0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x02];
        assert_eq!(BitReader::new(&too_big).varint(), Err(BitError::LongVarint));
    }
}
