//! The few Protocol Buffers wire-format pieces an ONNX model needs: varints, and
//! length-delimited fields (strings, bytes, nested messages). Field numbers are the ONNX
//! schema's (`onnx.proto`), given by the caller.

/// A message being written: its fields in the order they are added.
#[derive(Debug, Default, Clone)]
pub(super) struct Message {
    bytes: Vec<u8>,
}

/// Wire type of a varint field.
const VARINT: u64 = 0;
/// Wire type of a length-delimited field.
const LENGTH_DELIMITED: u64 = 2;

fn put_varint(out: &mut Vec<u8>, mut value: u64) {
    while value >= 0x80 {
        out.push((value as u8 & 0x7f) | 0x80);
        value >>= 7;
    }
    out.push(value as u8);
}

impl Message {
    /// An empty message.
    pub(super) fn new() -> Self {
        Self::default()
    }

    /// An integer field (int32 / int64 / enum; non-negative here).
    pub(super) fn int(mut self, field: u64, value: u64) -> Self {
        put_varint(&mut self.bytes, field << 3 | VARINT);
        put_varint(&mut self.bytes, value);
        self
    }

    /// A bytes field.
    pub(super) fn bytes(mut self, field: u64, value: &[u8]) -> Self {
        put_varint(&mut self.bytes, field << 3 | LENGTH_DELIMITED);
        put_varint(&mut self.bytes, value.len() as u64);
        self.bytes.extend_from_slice(value);
        self
    }

    /// A string field.
    pub(super) fn string(self, field: u64, value: &str) -> Self {
        self.bytes(field, value.as_bytes())
    }

    /// A nested message field.
    pub(super) fn message(self, field: u64, value: &Message) -> Self {
        self.bytes(field, &value.bytes)
    }

    /// The encoded message.
    pub(super) fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encodes_the_protobuf_documentation_examples() {
        // The encoding guide's examples: field 1 = 150 is 08 96 01; field 2 = "testing" is
        // 12 07 74 65 73 74 69 6e 67; a nested message 1 = 150 in field 3 is 1a 03 08 96 01.
        assert_eq!(Message::new().int(1, 150).into_bytes(), [0x08, 0x96, 0x01]);
        let s = Message::new().string(2, "testing").into_bytes();
        assert_eq!(s, [0x12, 0x07, 0x74, 0x65, 0x73, 0x74, 0x69, 0x6e, 0x67]);
        let inner = Message::new().int(1, 150);
        let nested = Message::new().message(3, &inner).into_bytes();
        assert_eq!(nested, [0x1a, 0x03, 0x08, 0x96, 0x01]);
        // A value needing ten bytes (the largest varint).
        let big = Message::new().int(1, u64::MAX).into_bytes();
        assert_eq!(big.len(), 11);
        assert_eq!(big[10], 0x01);
    }
}
