//! Bus logs that standard tools open: candump's log format (`(ts) iface 123#DEADBEEF`, which
//! can-utils' canplayer replays) and pcap with LINKTYPE_CAN_SOCKETCAN (227, Wireshark and tshark).

use std::io::{self, Write};

use snake_protocol::{CanId, ClassicFrame, FdFrame};

use crate::frame::BusFrame;
use crate::hub::Delivery;

/// pcap link type of SocketCAN frames.
const LINKTYPE_CAN_SOCKETCAN: u32 = 227;
/// Flag in the SocketCAN frame header marking a CAN FD frame (`CANFD_FDF`).
const CANFD_FDF: u8 = 0x04;

/// Writes `frames` as a candump log of interface `iface`.
pub fn write_candump(mut out: impl Write, iface: &str, frames: &[Delivery]) -> io::Result<()> {
    for d in frames {
        let (secs, micros) = split_time(d.at);
        write!(out, "({secs}.{micros:06}) {iface} {:03X}#", d.frame.id().raw())?;
        if let BusFrame::Fd(_) = d.frame {
            // candump marks FD frames with a second '#' and a flags digit.
            write!(out, "#{:X}", 0)?;
        }
        for b in d.frame.data() {
            write!(out, "{b:02X}")?;
        }
        writeln!(out)?;
    }
    Ok(())
}

/// Writes `frames` as a pcap file (LINKTYPE_CAN_SOCKETCAN, microsecond timestamps).
pub fn write_pcap(mut out: impl Write, frames: &[Delivery]) -> io::Result<()> {
    // Global header: magic, version 2.4, zone, sigfigs, snaplen, link type (little-endian file).
    out.write_all(&0xA1B2_C3D4u32.to_le_bytes())?;
    out.write_all(&2u16.to_le_bytes())?;
    out.write_all(&4u16.to_le_bytes())?;
    out.write_all(&[0; 8])?;
    out.write_all(&72u32.to_le_bytes())?;
    out.write_all(&LINKTYPE_CAN_SOCKETCAN.to_le_bytes())?;
    for d in frames {
        let data = d.frame.data();
        let (mtu, flags) = match d.frame {
            BusFrame::Classic(_) => (8, 0),
            BusFrame::Fd(_) => (64, CANFD_FDF),
        };
        let len = 8 + mtu;
        let (secs, micros) = split_time(d.at);
        out.write_all(&(secs as u32).to_le_bytes())?;
        out.write_all(&micros.to_le_bytes())?;
        out.write_all(&(len as u32).to_le_bytes())?;
        out.write_all(&(len as u32).to_le_bytes())?;
        // The SocketCAN header in pcap carries the id in network byte order.
        out.write_all(&u32::from(d.frame.id().raw()).to_be_bytes())?;
        out.write_all(&[data.len() as u8, flags, 0, 0])?;
        out.write_all(data)?;
        out.write_all(&vec![0; mtu - data.len()])?;
    }
    Ok(())
}

fn split_time(at: f64) -> (u64, u32) {
    let micros = (at.max(0.0) * 1e6).round() as u64;
    (micros / 1_000_000, (micros % 1_000_000) as u32)
}

/// Why a candump line does not parse.
#[derive(Debug, PartialEq, Eq)]
pub struct ParseError {
    /// 1-based line number.
    pub line: usize,
    /// What is wrong.
    pub why: &'static str,
}

impl std::fmt::Display for ParseError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "line {}: {}", self.line, self.why)
    }
}

impl std::error::Error for ParseError {}

/// Parses a candump log (the `-l` format) into timed frames with their interface names.
pub fn parse_candump(text: &str) -> Result<Vec<(String, Delivery)>, ParseError> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let err = |why| ParseError { line: i + 1, why };
        let mut parts = line.split_whitespace();
        let ts =
            parts.next().and_then(|t| t.strip_prefix('(')?.strip_suffix(')')).ok_or(err("no (timestamp)"))?;
        let at: f64 = ts.parse().map_err(|_| err("bad timestamp"))?;
        let iface = parts.next().ok_or(err("no interface"))?.to_owned();
        let body = parts.next().ok_or(err("no frame"))?;
        let (id, rest) = body.split_once('#').ok_or(err("no '#' in the frame"))?;
        let id = u16::from_str_radix(id, 16).map_err(|_| err("bad identifier"))?;
        let id = CanId::from_raw(id).map_err(|_| err("identifier over 11 bits"))?;
        let (fd, hex) = match rest.strip_prefix('#') {
            Some(fd) => (true, fd.get(1..).ok_or(err("no FD flags"))?),
            None => (false, rest),
        };
        if hex.len() % 2 != 0 {
            return Err(err("odd number of hex digits"));
        }
        let bytes: Vec<u8> = (0..hex.len())
            .step_by(2)
            .map(|k| hex.get(k..k + 2).and_then(|b| u8::from_str_radix(b, 16).ok()))
            .collect::<Option<_>>()
            .ok_or(err("bad hex data"))?;
        let frame = if fd {
            BusFrame::Fd(FdFrame::new(id, &bytes).map_err(|_| err("more than 64 bytes"))?)
        } else {
            BusFrame::Classic(ClassicFrame::new(id, &bytes).map_err(|_| err("more than 8 bytes"))?)
        };
        out.push((iface, Delivery { at, frame }));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn deliveries() -> Vec<Delivery> {
        vec![
            Delivery {
                at: 1.5,
                frame: BusFrame::Classic(
                    ClassicFrame::new(CanId::from_raw(0x143).unwrap(), &[1, 2, 0xAB]).unwrap(),
                ),
            },
            Delivery {
                at: 2.000_001,
                frame: BusFrame::Fd(FdFrame::new(CanId::from_raw(0x7C1).unwrap(), &[7; 12]).unwrap()),
            },
            Delivery {
                at: 3.0,
                frame: BusFrame::Classic(ClassicFrame::new(CanId::from_raw(0x080).unwrap(), &[]).unwrap()),
            },
        ]
    }

    #[test]
    fn candump_round_trips() {
        let mut text = Vec::new();
        write_candump(&mut text, "vcan0", &deliveries()).unwrap();
        let text = String::from_utf8(text).unwrap();
        assert!(text.starts_with("(1.500000) vcan0 143#0102AB\n(2.000001) vcan0 7C1##0070707"));
        let parsed = parse_candump(&text).unwrap();
        assert_eq!(
            parsed.iter().map(|(_, d)| d.frame).collect::<Vec<_>>(),
            deliveries().iter().map(|d| d.frame).collect::<Vec<_>>()
        );
        assert!(parsed.iter().all(|(iface, _)| iface == "vcan0"));
    }

    #[test]
    fn bad_lines_say_where() {
        assert_eq!(
            parse_candump("(1.0) vcan0 123#0").unwrap_err(),
            ParseError { line: 1, why: "odd number of hex digits" }
        );
        assert_eq!(parse_candump("\n1.0 vcan0 123#00").unwrap_err().line, 2);
        assert!(parse_candump("(1.0) vcan0 923#00").is_err());
        assert!(parse_candump("(1.0) vcan0 123#000000000000000000").is_err());
    }

    #[test]
    fn pcap_records_have_the_socketcan_layout() {
        let mut out = Vec::new();
        write_pcap(&mut out, &deliveries()).unwrap();
        assert_eq!(&out[..4], &0xA1B2_C3D4u32.to_le_bytes());
        assert_eq!(u32::from_le_bytes(out[20..24].try_into().unwrap()), 227);
        // First record: 16-byte header, then a 16-byte classic SocketCAN frame.
        let rec = &out[24..];
        assert_eq!(u32::from_le_bytes(rec[8..12].try_into().unwrap()), 16);
        assert_eq!(&rec[16..20], &[0, 0, 0x01, 0x43]);
        assert_eq!(rec[20], 3);
        assert_eq!(&rec[24..27], &[1, 2, 0xAB]);
        assert_eq!(out.len(), 24 + (16 + 16) + (16 + 72) + (16 + 16));
    }
}
