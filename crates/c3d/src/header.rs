//! The 512-byte header block.
//!
//! Word numbers in the docs are 1-based 16-bit words, as in the C3D User Guide. The byte order
//! (and the float format) is that of the processor type stored in the parameter section.

use crate::dec::Processor;
use crate::error::Error;
use serde::Serialize;

/// One event stored in the header (at most 18).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeaderEvent {
    /// Four-character label, trimmed.
    pub label: String,
    /// Time in seconds.
    pub time: f64,
    /// Raw display flag byte (c3d.org: 1 = on, 0 = off).
    pub display_flag: u8,
}

/// The 4 bytes that start the parameter section.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ParameterSectionHeader {
    /// Byte 1 (meaningless in C3D files).
    pub byte1: u8,
    /// Byte 2 (meaningless in C3D files).
    pub byte2: u8,
    /// Byte 3: the declared number of parameter blocks.
    pub parameter_block_count: u8,
    /// Byte 4: processor type (84 Intel, 85 DEC, 86 SGI).
    pub processor_byte: u8,
}

/// The decoded header.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// Byte 1: first block of the parameter section (1-based).
    pub parameter_block: u8,
    /// Byte 2: should be 0x50.
    pub magic_byte: u8,
    /// The first 4 bytes of the parameter section.
    pub parameter_section_header: ParameterSectionHeader,
    /// Processor type (from the parameter section).
    pub processor: Processor,
    /// Word 2: number of 3-D points.
    pub point_count: u16,
    /// Word 3: analog words per 3-D frame (channels × samples per frame).
    pub analog_measurements_per_frame: u16,
    /// Word 4: first frame number (raw, unsigned).
    pub first_frame: u16,
    /// Word 5: last frame number (raw, unsigned).
    pub last_frame: u16,
    /// Word 6: maximum interpolation gap.
    pub max_interpolation_gap: u16,
    /// Words 7–8: point scale (negative = float storage).
    pub point_scale: f32,
    /// Word 9: first block of the data section (1-based).
    pub data_start_block: u16,
    /// Word 10: analog samples per channel per 3-D frame.
    pub analog_samples_per_frame: u16,
    /// Words 11–12: 3-D frame rate in Hz.
    pub frame_rate: f32,
    /// Word 148.
    pub label_range_key: u16,
    /// Word 149.
    pub label_range_block: u16,
    /// Word 150 (12345 = 4-character event labels).
    pub event_label_key: u16,
    /// Word 151 (signed).
    pub event_count: i16,
    /// The header events (`min(event_count, 18)` of them).
    pub events: Vec<HeaderEvent>,
    /// Size of the whole file in bytes.
    pub file_size_bytes: usize,
}

/// For a file whose header cannot be read: [`Error::NotC3d`] when its second byte is not the
/// C3D key 0x50 (a text file, an image), so that the message says so instead of naming a
/// field of a header that is not there. `None` for an empty file or one with the key.
fn not_c3d(bytes: &[u8]) -> Option<Error> {
    let (&first, &second) = (bytes.first()?, bytes.get(1).unwrap_or(&0));
    if bytes.len() >= 2 && second == 0x50 {
        return None;
    }
    let head = &bytes[..bytes.len().min(64)];
    let text = head
        .iter()
        .all(|&b| b.is_ascii_graphic() || b.is_ascii_whitespace());
    Some(Error::NotC3d {
        first,
        second,
        text,
    })
}

impl Header {
    /// True when points are stored as floats (negative scale).
    pub fn is_float(&self) -> bool {
        self.point_scale < 0.0
    }

    /// Word 3 ÷ word 10 (0 when word 10 is 0).
    pub fn analog_channels(&self) -> u16 {
        self.analog_measurements_per_frame
            .checked_div(self.analog_samples_per_frame)
            .unwrap_or(0)
    }

    /// Parse the header. `bytes` is the whole file.
    pub fn parse(bytes: &[u8]) -> Result<Header, Error> {
        Self::parse_c3d(bytes).map_err(|e| not_c3d(bytes).unwrap_or(e))
    }

    fn parse_c3d(bytes: &[u8]) -> Result<Header, Error> {
        if bytes.len() < 512 {
            return Err(Error::Truncated {
                what: "the 512-byte header".into(),
                offset: 0,
                needed: 512,
                len: bytes.len(),
            });
        }
        let parameter_block = bytes[0];
        if parameter_block == 0 {
            return Err(Error::Header {
                offset: 0,
                message: "byte 1 (first parameter block) is 0".into(),
            });
        }
        let ps = (usize::from(parameter_block) - 1) * 512;
        if ps + 4 > bytes.len() {
            return Err(Error::Truncated {
                what: format!(
                    "the parameter section header (block {parameter_block} from header byte 1)"
                ),
                offset: ps,
                needed: 4,
                len: bytes.len(),
            });
        }
        let psh = ParameterSectionHeader {
            byte1: bytes[ps],
            byte2: bytes[ps + 1],
            parameter_block_count: bytes[ps + 2],
            processor_byte: bytes[ps + 3],
        };
        let processor = match Processor::from_byte(psh.processor_byte) {
            Some(p) => p,
            None => {
                return Err(Error::Header {
                    offset: ps + 3,
                    message: format!(
                        "unknown processor type {} in the parameter section (expected 84 Intel, 85 DEC or 86 SGI)",
                        psh.processor_byte
                    ),
                });
            }
        };
        Ok(Self::parse_with(bytes, processor, psh))
    }

    fn parse_with(bytes: &[u8], p: Processor, psh: ParameterSectionHeader) -> Header {
        let w = |n: usize| p.u16([bytes[(n - 1) * 2], bytes[(n - 1) * 2 + 1]]);
        let f = |n: usize| {
            let o = (n - 1) * 2;
            p.f32([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]])
        };
        let event_count = w(151) as i16;
        let n_ev = event_count.clamp(0, 18) as usize;
        let mut events = Vec::with_capacity(n_ev);
        for i in 0..n_ev {
            let t = f(153 + 2 * i);
            let flag = bytes[(189 - 1) * 2 + i];
            let lo = (199 - 1) * 2 + 4 * i;
            let label = crate::parameters::decode_str(&bytes[lo..lo + 4]);
            events.push(HeaderEvent {
                label,
                time: f64::from(t),
                display_flag: flag,
            });
        }
        Header {
            parameter_block: bytes[0],
            magic_byte: bytes[1],
            parameter_section_header: psh,
            processor: p,
            point_count: w(2),
            analog_measurements_per_frame: w(3),
            first_frame: w(4),
            last_frame: w(5),
            max_interpolation_gap: w(6),
            point_scale: f(7),
            data_start_block: w(9),
            analog_samples_per_frame: w(10),
            frame_rate: f(11),
            label_range_key: w(148),
            label_range_block: w(149),
            event_label_key: w(150),
            event_count,
            events,
            file_size_bytes: bytes.len(),
        }
    }

    /// Encode this header as 512 bytes (used by the writer).
    pub(crate) fn encode(&self) -> [u8; 512] {
        let p = self.processor;
        let mut b = [0u8; 512];
        b[0] = self.parameter_block;
        b[1] = self.magic_byte;
        let mut put = |n: usize, v: u16| {
            let e = p.put_i16(v as i16);
            b[(n - 1) * 2] = e[0];
            b[(n - 1) * 2 + 1] = e[1];
        };
        put(2, self.point_count);
        put(3, self.analog_measurements_per_frame);
        put(4, self.first_frame);
        put(5, self.last_frame);
        put(6, self.max_interpolation_gap);
        put(9, self.data_start_block);
        put(10, self.analog_samples_per_frame);
        put(148, self.label_range_key);
        put(149, self.label_range_block);
        put(150, self.event_label_key);
        put(151, self.event_count as u16);
        let putf = |n: usize, v: f32, b: &mut [u8; 512]| {
            let e = p.put_f32(v);
            b[(n - 1) * 2..(n - 1) * 2 + 4].copy_from_slice(&e);
        };
        putf(7, self.point_scale, &mut b);
        putf(11, self.frame_rate, &mut b);
        for (i, ev) in self.events.iter().take(18).enumerate() {
            putf(153 + 2 * i, ev.time as f32, &mut b);
            b[(189 - 1) * 2 + i] = ev.display_flag;
            let lo = (199 - 1) * 2 + 4 * i;
            let mut lab = [b' '; 4];
            for (d, s) in lab.iter_mut().zip(ev.label.bytes()) {
                *d = s;
            }
            b[lo..lo + 4].copy_from_slice(&lab);
        }
        b
    }
}
