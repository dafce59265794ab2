//! glTF reading and lossless writing (JSON edited, binary data kept byte-identical).
