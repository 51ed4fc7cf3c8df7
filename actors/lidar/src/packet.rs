//! VLP-32C data packets: the 1206-byte UDP payloads the sensor sends to port 2368.
//!
//! Layout (VLP-32C user manual, "Data Packet Structure"; all fields little-endian):
//!
//! | offset | bytes | field |
//! |---|---|---|
//! | `100 × b` | 2 | block `b` flag, `FF EE` |
//! | `100 × b + 2` | 2 | block azimuth, hundredths of a degree, 0 ..= 35999 |
//! | `100 × b + 4 + 3 × c` | 2 + 1 | channel `c`: distance (4 mm units, 0 = no return), reflectivity |
//! | 1200 | 4 | timestamp, microseconds past the top of the hour |
//! | 1204 | 1 | return mode: `0x37` strongest, `0x38` last, `0x39` dual |
//! | 1205 | 1 | product id: `0x28` VLP-32C |
//!
//! [`DataPacket::parse`] checks every field it relies on and never panics;
//! [`DataPacket::firings`] yields each measurement with its interpolated azimuth and firing
//! time ([`crate::timing`]).

use crate::timing;

/// Bytes in one data packet (the UDP payload).
pub const PACKET_LEN: usize = 1206;
/// Data blocks per packet.
pub const BLOCKS: usize = 12;
/// Channels (lasers) per block.
pub const CHANNELS: usize = 32;
/// Bytes per data block.
pub const BLOCK_LEN: usize = 4 + 3 * CHANNELS;
/// The block flag as its two bytes on the wire.
pub const BLOCK_FLAG: [u8; 2] = [0xFF, 0xEE];
/// The product id of the VLP-32C.
pub const PRODUCT_VLP32C: u8 = 0x28;
/// The UDP port the sensor sends data packets to by default.
pub const DATA_PORT: u16 = 2368;
/// Azimuth units in one turn (hundredths of a degree).
pub const AZIMUTH_UNITS: u16 = 36_000;
/// The timestamp's range: microseconds in one hour.
pub const HOUR_US: u32 = 3_600_000_000;

/// Which returns the sensor reports (factory byte 1204).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReturnMode {
    /// The strongest return of each firing (`0x37`).
    Strongest,
    /// The last return of each firing (`0x38`).
    Last,
    /// Both: blocks in pairs sharing an azimuth, the even block the last return, the odd
    /// the strongest (or the second strongest where the two coincide) (`0x39`).
    Dual,
}

impl ReturnMode {
    /// The mode's byte in the packet.
    pub const fn byte(self) -> u8 {
        match self {
            ReturnMode::Strongest => 0x37,
            ReturnMode::Last => 0x38,
            ReturnMode::Dual => 0x39,
        }
    }

    /// The mode a byte names.
    pub const fn from_byte(b: u8) -> Option<Self> {
        match b {
            0x37 => Some(ReturnMode::Strongest),
            0x38 => Some(ReturnMode::Last),
            0x39 => Some(ReturnMode::Dual),
            _ => None,
        }
    }
}

/// Which return one measurement is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ReturnKind {
    /// The strongest return (or, in dual mode where it equals the last, the second strongest).
    Strongest,
    /// The last return.
    Last,
}

/// Why a packet was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PacketError {
    /// Not 1206 bytes.
    #[error("packet is {0} bytes, expected {PACKET_LEN}")]
    WrongLength(usize),
    /// A block does not start with `FF EE`.
    #[error("block {block} starts with {flag:#06x}, expected 0xffee")]
    BadFlag {
        /// The block, 0 ..= 11.
        block: usize,
        /// Its first two bytes, big-endian as written on the wire.
        flag: u16,
    },
    /// A block azimuth of 360° or more.
    #[error("block {block} azimuth {azimuth} is not below {AZIMUTH_UNITS} hundredths of a degree")]
    BadAzimuth {
        /// The block, 0 ..= 11.
        block: usize,
        /// Its azimuth, hundredths of a degree.
        azimuth: u16,
    },
    /// A timestamp of an hour or more.
    #[error("timestamp {0} us is past the hour")]
    BadTimestamp(u32),
    /// A product id other than the VLP-32C's.
    #[error("product id {0:#04x} is not the VLP-32C's ({PRODUCT_VLP32C:#04x})")]
    UnknownProduct(u8),
    /// A return-mode byte other than strongest, last or dual.
    #[error("return mode {0:#04x} is none of 0x37 (strongest), 0x38 (last), 0x39 (dual)")]
    UnknownReturnMode(u8),
    /// Dual mode, but the two blocks of a pair have different azimuths.
    #[error("dual-return blocks {block} and {} differ in azimuth", block + 1)]
    DualPairMismatch {
        /// The pair's even block.
        block: usize,
    },
}

/// [`PacketError`] without its details, for counting refusals by reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PacketErrorKind {
    /// [`PacketError::WrongLength`].
    WrongLength,
    /// [`PacketError::BadFlag`].
    BadFlag,
    /// [`PacketError::BadAzimuth`].
    BadAzimuth,
    /// [`PacketError::BadTimestamp`].
    BadTimestamp,
    /// [`PacketError::UnknownProduct`].
    UnknownProduct,
    /// [`PacketError::UnknownReturnMode`].
    UnknownReturnMode,
    /// [`PacketError::DualPairMismatch`].
    DualPairMismatch,
}

impl PacketErrorKind {
    /// Every kind, in the order of [`PacketErrorKind::index`].
    pub const ALL: [PacketErrorKind; 7] = [
        PacketErrorKind::WrongLength,
        PacketErrorKind::BadFlag,
        PacketErrorKind::BadAzimuth,
        PacketErrorKind::BadTimestamp,
        PacketErrorKind::UnknownProduct,
        PacketErrorKind::UnknownReturnMode,
        PacketErrorKind::DualPairMismatch,
    ];

    /// Its position in [`PacketErrorKind::ALL`].
    pub const fn index(self) -> usize {
        self as usize
    }

    /// A short snake_case name, for counters and logs.
    pub const fn as_str(self) -> &'static str {
        match self {
            PacketErrorKind::WrongLength => "wrong_length",
            PacketErrorKind::BadFlag => "bad_flag",
            PacketErrorKind::BadAzimuth => "bad_azimuth",
            PacketErrorKind::BadTimestamp => "bad_timestamp",
            PacketErrorKind::UnknownProduct => "unknown_product",
            PacketErrorKind::UnknownReturnMode => "unknown_return_mode",
            PacketErrorKind::DualPairMismatch => "dual_pair_mismatch",
        }
    }
}

impl PacketError {
    /// The reason without its details.
    pub const fn kind(&self) -> PacketErrorKind {
        match self {
            PacketError::WrongLength(_) => PacketErrorKind::WrongLength,
            PacketError::BadFlag { .. } => PacketErrorKind::BadFlag,
            PacketError::BadAzimuth { .. } => PacketErrorKind::BadAzimuth,
            PacketError::BadTimestamp(_) => PacketErrorKind::BadTimestamp,
            PacketError::UnknownProduct(_) => PacketErrorKind::UnknownProduct,
            PacketError::UnknownReturnMode(_) => PacketErrorKind::UnknownReturnMode,
            PacketError::DualPairMismatch { .. } => PacketErrorKind::DualPairMismatch,
        }
    }
}

/// One channel's measurement as sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Measurement {
    /// Distance in the calibration's distance units (4 mm on the VLP-32C); 0: no return.
    pub distance: u16,
    /// Calibrated reflectivity, 0 ..= 255.
    pub reflectivity: u8,
}

/// One data block: one azimuth and the 32 channels fired there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Block {
    /// The azimuth of the block's first firing, hundredths of a degree, clockwise from the
    /// sensor's forward axis seen from above.
    pub azimuth: u16,
    /// The 32 channels, in channel (laser id) order.
    pub channels: [Measurement; CHANNELS],
}

/// A parsed, checked data packet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DataPacket {
    /// The 12 data blocks.
    pub blocks: [Block; BLOCKS],
    /// Microseconds past the top of the hour of the first firing of block 0.
    pub timestamp_us: u32,
    /// Which returns the packet holds.
    pub return_mode: ReturnMode,
}

/// One measurement with where and when it was fired.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Firing {
    /// The block it came in, 0 ..= 11.
    pub block: usize,
    /// The channel (laser id), 0 ..= 31.
    pub channel: usize,
    /// The azimuth at the instant of the firing, degrees in [0, 360), interpolated between
    /// the block's azimuth and the next sequence's; before the laser's own rotation
    /// correction.
    pub azimuth_deg: f64,
    /// Microseconds after the packet's timestamp ([`crate::timing`]).
    pub offset_us: f64,
    /// What it measured.
    pub measurement: Measurement,
    /// Which return it is.
    pub kind: ReturnKind,
}

fn u16_at(b: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([b[i], b[i + 1]])
}

impl DataPacket {
    /// Parse and check one UDP payload.
    pub fn parse(bytes: &[u8]) -> Result<Self, PacketError> {
        if bytes.len() != PACKET_LEN {
            return Err(PacketError::WrongLength(bytes.len()));
        }
        let product = bytes[1205];
        if product != PRODUCT_VLP32C {
            return Err(PacketError::UnknownProduct(product));
        }
        let mode_byte = bytes[1204];
        let return_mode = ReturnMode::from_byte(mode_byte).ok_or(PacketError::UnknownReturnMode(mode_byte))?;
        let timestamp_us = u32::from_le_bytes([bytes[1200], bytes[1201], bytes[1202], bytes[1203]]);
        if timestamp_us >= HOUR_US {
            return Err(PacketError::BadTimestamp(timestamp_us));
        }
        let empty = Block { azimuth: 0, channels: [Measurement::default(); CHANNELS] };
        let mut blocks = [empty; BLOCKS];
        for (i, block) in blocks.iter_mut().enumerate() {
            let at = i * BLOCK_LEN;
            if bytes[at..at + 2] != BLOCK_FLAG {
                return Err(PacketError::BadFlag { block: i, flag: u16::from_be_bytes([bytes[at], bytes[at + 1]]) });
            }
            let azimuth = u16_at(bytes, at + 2);
            if azimuth >= AZIMUTH_UNITS {
                return Err(PacketError::BadAzimuth { block: i, azimuth });
            }
            block.azimuth = azimuth;
            for (c, m) in block.channels.iter_mut().enumerate() {
                let p = at + 4 + 3 * c;
                *m = Measurement { distance: u16_at(bytes, p), reflectivity: bytes[p + 2] };
            }
        }
        if return_mode == ReturnMode::Dual {
            if let Some(pair) = (0..BLOCKS).step_by(2).find(|&b| blocks[b].azimuth != blocks[b + 1].azimuth) {
                return Err(PacketError::DualPairMismatch { block: pair });
            }
        }
        Ok(Self { blocks, timestamp_us, return_mode })
    }

    /// The packet back as its 1206 bytes.
    pub fn to_bytes(&self) -> [u8; PACKET_LEN] {
        let mut out = [0u8; PACKET_LEN];
        for (i, block) in self.blocks.iter().enumerate() {
            let at = i * BLOCK_LEN;
            out[at..at + 2].copy_from_slice(&BLOCK_FLAG);
            out[at + 2..at + 4].copy_from_slice(&block.azimuth.to_le_bytes());
            for (c, m) in block.channels.iter().enumerate() {
                let p = at + 4 + 3 * c;
                out[p..p + 2].copy_from_slice(&m.distance.to_le_bytes());
                out[p + 2] = m.reflectivity;
            }
        }
        out[1200..1204].copy_from_slice(&self.timestamp_us.to_le_bytes());
        out[1204] = self.return_mode.byte();
        out[1205] = PRODUCT_VLP32C;
        out
    }

    /// The azimuth step from block `block`'s sequence to the next one, hundredths of a
    /// degree: the next sequence's azimuth minus this one's (modulo a turn), the last
    /// sequence taking the step before it (as ROS `velodyne_pointcloud` does).
    pub fn azimuth_step(&self, block: usize) -> f64 {
        let stride = if self.return_mode == ReturnMode::Dual { 2 } else { 1 };
        let first = block - block % stride;
        let (from, to) = if first + stride < BLOCKS { (first, first + stride) } else { (first - stride, first) };
        let diff = (i32::from(self.blocks[to].azimuth) - i32::from(self.blocks[from].azimuth)).rem_euclid(36_000);
        f64::from(diff)
    }

    /// Which return block `block` holds.
    pub fn kind_of(&self, block: usize) -> ReturnKind {
        match self.return_mode {
            ReturnMode::Strongest => ReturnKind::Strongest,
            ReturnMode::Last => ReturnKind::Last,
            ReturnMode::Dual if block.is_multiple_of(2) => ReturnKind::Last,
            ReturnMode::Dual => ReturnKind::Strongest,
        }
    }

    /// Block `block`'s firing of `channel` (both in range).
    pub fn firing(&self, block: usize, channel: usize) -> Firing {
        let step = self.azimuth_step(block);
        let az = f64::from(self.blocks[block].azimuth) + step * timing::sequence_fraction(channel);
        Firing {
            block,
            channel,
            azimuth_deg: (az / 100.0).rem_euclid(360.0),
            offset_us: timing::firing_offset_us(block, channel, self.return_mode),
            measurement: self.blocks[block].channels[channel],
            kind: self.kind_of(block),
        }
    }

    /// Every firing of blocks `blocks`, in packet order, returns or not.
    pub fn firings_in(&self, blocks: std::ops::Range<usize>) -> impl Iterator<Item = Firing> + '_ {
        let blocks = blocks.start.min(BLOCKS)..blocks.end.min(BLOCKS);
        blocks.flat_map(move |b| (0..CHANNELS).map(move |c| self.firing(b, c)))
    }

    /// Every firing of the packet, in packet order, returns or not.
    pub fn firings(&self) -> impl Iterator<Item = Firing> + '_ {
        self.firings_in(0..BLOCKS)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn packet(mode: ReturnMode) -> [u8; PACKET_LEN] {
        let blocks = std::array::from_fn(|b| Block {
            azimuth: (if mode == ReturnMode::Dual { 35_980 + 20 * (b as u16 / 2) } else { 35_980 + 20 * b as u16 })
                % 36_000,
            channels: std::array::from_fn(|c| Measurement { distance: 1000 + c as u16, reflectivity: b as u8 }),
        });
        DataPacket { blocks, timestamp_us: 1234, return_mode: mode }.to_bytes()
    }

    #[test]
    fn bytes_round_trip_and_fields_land_where_the_manual_says() {
        let bytes = packet(ReturnMode::Strongest);
        assert_eq!(&bytes[0..2], &[0xFF, 0xEE]);
        assert_eq!(u16::from_le_bytes([bytes[102], bytes[103]]), 0, "block 1 wraps to 0");
        assert_eq!(u16::from_le_bytes([bytes[104], bytes[105]]), 1000);
        assert_eq!(bytes[1205], 0x28);
        let p = DataPacket::parse(&bytes).unwrap();
        assert_eq!(p.to_bytes(), bytes);
        assert_eq!(p.firings().count(), BLOCKS * CHANNELS);
    }

    #[test]
    fn azimuths_interpolate_across_the_wrap() {
        let p = DataPacket::parse(&packet(ReturnMode::Strongest)).unwrap();
        let f = p.firing(0, 31);
        assert!((f.azimuth_deg - (359.8 + 0.2 * 15.0 * 2.304 / 55.296)).abs() < 1e-9, "{}", f.azimuth_deg);
        let last = p.firing(11, 0);
        assert!((p.azimuth_step(11) - 20.0).abs() < 1e-12 && (last.azimuth_deg - 2.0).abs() < 1e-9);
    }

    #[test]
    fn dual_pairs_share_azimuth_and_timing() {
        let p = DataPacket::parse(&packet(ReturnMode::Dual)).unwrap();
        let (a, b) = (p.firing(4, 7), p.firing(5, 7));
        assert_eq!((a.kind, b.kind), (ReturnKind::Last, ReturnKind::Strongest));
        assert_eq!((a.azimuth_deg, a.offset_us), (b.azimuth_deg, b.offset_us));
        assert!((a.offset_us - (2.0 * 55.296 + 3.0 * 2.304)).abs() < 1e-9);
        assert!((p.azimuth_step(10) - 20.0).abs() < 1e-12);
        let mut bad = packet(ReturnMode::Dual);
        bad[102] ^= 1;
        assert_eq!(DataPacket::parse(&bad), Err(PacketError::DualPairMismatch { block: 0 }));
    }

    #[test]
    fn each_refusal_names_its_reason() {
        let good = packet(ReturnMode::Last);
        let with = |i: usize, v: u8| {
            let mut b = good;
            b[i] = v;
            DataPacket::parse(&b)
        };
        assert_eq!(DataPacket::parse(&good[..1205]), Err(PacketError::WrongLength(1205)));
        assert_eq!(with(300, 0x00), Err(PacketError::BadFlag { block: 3, flag: 0x00EE }));
        assert_eq!(with(1205, 0x22), Err(PacketError::UnknownProduct(0x22)));
        assert_eq!(with(1204, 0x10), Err(PacketError::UnknownReturnMode(0x10)));
        assert_eq!(with(1203, 0xFF).map_err(|e| e.kind()), Err(PacketErrorKind::BadTimestamp));
        assert_eq!(with(203, 0xFF).map_err(|e| e.kind()), Err(PacketErrorKind::BadAzimuth));
        for (i, k) in PacketErrorKind::ALL.iter().enumerate() {
            assert_eq!(k.index(), i);
        }
    }
}
