//! Codec properties over every message type, and the bit-stuffing count against worked examples.

use proptest::prelude::*;

use crate::auth::{Auth, AuthOp, AuthStatus, RobotSecret, tags_match};
use crate::busload::{Schedule, frame_bits, stuff_bits, unstuffed_bits, worst_case_bits};
use crate::plant::{ActuatorFrame, JointSensor, PlantMessage, SensorFrame};
use crate::transfer::{AckStatus, TransferAck, TransferControl, TransferData, TransferKind};
use crate::units::{Fixed16, Fixed32, Roll};
use crate::*;

fn module() -> impl Strategy<Value = ModuleId> {
    (1u8..=63).prop_map(|m| ModuleId::new(m).unwrap())
}

fn dest() -> impl Strategy<Value = Destination> {
    prop_oneof![Just(Destination::All), module().prop_map(Destination::Module)]
}

fn source() -> impl Strategy<Value = Source> {
    prop_oneof![Just(Source::Brain), module().prop_map(Source::Module)]
}

fn pick<T: Copy + core::fmt::Debug + 'static>(all: &'static [T]) -> impl Strategy<Value = T> {
    proptest::sample::select(all)
}

fn fixed16<U: units::Unit + core::fmt::Debug + 'static>() -> impl Strategy<Value = Fixed16<U>> {
    any::<i16>().prop_map(Fixed16::from_raw)
}

fn faults() -> impl Strategy<Value = FaultSet> {
    proptest::collection::vec(pick(&Fault::ALL), 0..4).prop_map(FaultSet::from_iter)
}

fn finite() -> impl Strategy<Value = f32> {
    any::<f32>().prop_filter("finite", |v| v.is_finite())
}

fn message() -> impl Strategy<Value = Message> {
    let realtime = prop_oneof![
        (source(), pick(StopCause::ALL)).prop_map(|(source, cause)| Message::EStop(EStop { source, cause })),
        (module(), pick(Axis::ALL), faults())
            .prop_map(|(source, axis, faults)| Message::Fault(FaultReport { source, axis, faults })),
        any::<u8>().prop_map(|counter| Message::Sync(Sync { counter })),
        (
            0u8..=15,
            proptest::array::uniform4(proptest::option::of(any::<i16>().prop_filter("", |t| *t != i16::MIN)))
        )
            .prop_map(|(g, ts)| Message::GroupTorque(GroupTorque {
                group: GroupIndex::new(g).unwrap(),
                torques: ts.map(|t| t.map(Fixed16::from_raw)),
            })),
        (dest(), 0u8..4, pick(Axis::ALL), 1u8..=3).prop_map(|(dest, c, axis, mask)| {
            let mask = AxisMask::from_code(mask).unwrap();
            let command = [
                Command::Stop(mask),
                Command::ClearFaults(mask),
                Command::SetGaitAxis(axis),
                Command::LoadDefaults(mask),
            ][c as usize];
            Message::NodeCommand(NodeCommand { dest, command })
        }),
        (dest(), pick(Axis::ALL), pick(Mode::ALL), fixed16(), fixed16(), fixed16()).prop_map(
            |(dest, axis, mode, position, speed, torque)| {
                let (position, speed, torque) = if mode == Mode::Off {
                    (Fixed16::ZERO, Fixed16::ZERO, Fixed16::ZERO)
                } else {
                    (position, speed, torque)
                };
                Message::Setpoint(Setpoint { dest, axis, mode, position, speed, torque })
            }
        ),
        (module(), pick(Axis::ALL), fixed16(), fixed16(), fixed16(), faults(), 0u8..8).prop_map(
            |(source, axis, angle, speed, torque, faults, limits)| {
                let limits = LimitSet::from_bits(limits).unwrap();
                Message::JointState(JointState { source, axis, angle, speed, torque, faults, limits })
            }
        ),
        (module(), fixed16(), fixed16(), fixed16(), any::<bool>(), any::<i8>()).prop_map(
            |(module, lateral, vx, vy, contact, roll)| {
                let roll = Roll::from_raw(roll);
                Message::BodyState(BodyState { module, lateral, vx, vy, contact, roll })
            }
        ),
    ];
    let service = prop_oneof![
        (source(), pick(NodeState::ALL), pick(Mode::ALL), pick(Mode::ALL), any::<[u16; 3]>()).prop_map(
            |(source, state, yaw, pitch, [uptime_s, rejected, bus_errors])| {
                Message::Heartbeat(Heartbeat {
                    source,
                    state,
                    modes: [yaw, pitch],
                    uptime_s,
                    rejected,
                    bus_errors,
                })
            }
        ),
        (dest(), pick(Axis::ALL), any::<u8>(), proptest::option::of(finite())).prop_map(
            |(dest, axis, p, v)| {
                let op = v.map_or(ParamOp::Read, ParamOp::Write);
                Message::ParamRequest(ParamRequest { dest, axis, param: ParamId(p), op })
            }
        ),
        (module(), pick(Axis::ALL), any::<u8>(), any::<bool>(), pick(ParamStatus::ALL), finite()).prop_map(
            |(source, axis, p, write, status, value)| {
                Message::ParamResponse(ParamResponse {
                    source,
                    axis,
                    param: ParamId(p),
                    write,
                    status,
                    value,
                })
            }
        ),
        (dest(), any::<u8>(), pick(TransferKind::ALL), any::<u32>(), 0u8..3, any::<u32>()).prop_map(
            |(dest, session, kind, len, op, crc)| {
                Message::TransferControl(match op {
                    0 => TransferControl::Start { dest, session, kind, len },
                    1 => TransferControl::End { dest, session, crc },
                    _ => TransferControl::Abort { dest, session },
                })
            }
        ),
        (dest(), any::<u8>(), proptest::collection::vec(any::<u8>(), 1..=7))
            .prop_map(|(dest, seq, b)| Message::TransferData(TransferData::new(dest, seq, &b).unwrap())),
        (source(), any::<u8>(), pick(AckStatus::ALL), any::<u32>()).prop_map(
            |(source, session, status, received)| {
                Message::TransferAck(TransferAck { source, session, status, received })
            }
        ),
    ];
    let op = prop_oneof![
        Just(AuthOp::Request),
        any::<[u8; 6]>().prop_map(|nonce| AuthOp::Challenge { nonce }),
        (any::<u8>(), any::<[u8; 6]>()).prop_map(|(seconds, tag)| AuthOp::Open { seconds, tag }),
        (pick(AuthStatus::ALL), any::<u8>()).prop_map(|(status, seconds)| AuthOp::Status { status, seconds }),
        Just(AuthOp::Close),
    ];
    let auth = (module(), op).prop_map(|(module, op)| Message::Auth(Auth { module, op }));
    prop_oneof![realtime, service, auth]
}

fn plant_message() -> impl Strategy<Value = PlantMessage> {
    let sensor = (any::<i32>(), any::<i32>(), any::<i32>()).prop_map(|(a, s, c)| JointSensor {
        angle: Fixed32::from_raw(a),
        speed: Fixed32::from_raw(s),
        current: Fixed32::from_raw(c),
    });
    prop_oneof![
        (module(), any::<u32>(), proptest::array::uniform2(proptest::option::of(sensor)))
            .prop_map(|(module, seq, joints)| PlantMessage::Sensor(SensorFrame { module, seq, joints })),
        (module(), any::<u32>(), any::<[i32; 2]>()).prop_map(|(module, seq, t)| {
            PlantMessage::Actuator(ActuatorFrame { module, seq, torques: t.map(Fixed32::from_raw) })
        }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4096))]

    #[test]
    fn every_message_round_trips(msg in message()) {
        let frame = msg.encode();
        prop_assert!(frame.data().len() <= 8);
        prop_assert_eq!(Message::decode(frame.id().raw(), frame.data()), Ok(msg));
    }

    #[test]
    fn every_plant_message_round_trips(msg in plant_message()) {
        let frame = msg.encode();
        prop_assert!(FD_LENGTHS.contains(&frame.data().len()));
        prop_assert_eq!(PlantMessage::decode(frame.id().raw(), frame.data()), Ok(msg));
        prop_assert_eq!(Message::decode(frame.id().raw(), frame.data()), Err(DecodeError::WrongBus));
    }

    #[test]
    fn decoding_is_total_and_canonical(id in 0u16..0x900, data in proptest::collection::vec(any::<u8>(), 0..=8)) {
        if let Ok(msg) = Message::decode(id, &data) {
            let frame = msg.encode();
            prop_assert_eq!(frame.id().raw(), id);
            prop_assert_eq!(frame.data(), &data[..]);
        }
    }

    #[test]
    fn plant_decoding_is_total_and_canonical(id in 0u16..0x900, data in proptest::collection::vec(any::<u8>(), 0..=64)) {
        if let Ok(msg) = PlantMessage::decode(id, &data) {
            let frame = msg.encode();
            prop_assert_eq!(frame.id().raw(), id);
            prop_assert_eq!(frame.data(), &data[..]);
        }
    }

    #[test]
    fn accepted_valid_frames_decode_from_nearby_bytes(msg in message(), flip in 0usize..64) {
        // Single-bit corruption either decodes canonically or is refused; it never panics.
        let frame = msg.encode();
        let mut data = frame.data().to_vec();
        if let Some(b) = data.get_mut(flip / 8) {
            *b ^= 1 << (flip % 8);
        }
        if let Ok(m) = Message::decode(frame.id().raw(), &data) {
            let again = m.encode();
            prop_assert_eq!(again.data(), &data[..]);
        }
    }

    #[test]
    fn stuffing_never_exceeds_the_worst_case(msg in message()) {
        let frame = msg.encode();
        prop_assert!(frame_bits(&frame) <= worst_case_bits(frame.data().len()));
    }
}

#[test]
fn crc15_matches_the_catalogue_check_value() {
    // CRC-15/CAN of "123456789" is 0x059E (Greg Cook's CRC catalogue).
    let bits = b"123456789".iter().fold(0u128, |acc, &b| acc << 8 | u128::from(b));
    assert_eq!(crate::busload::crc15(bits, 72), 0x059E);
}

#[test]
fn all_zero_frame_stuffing_worked_by_hand() {
    // id 0x000, DLC 8, eight 0x00 bytes. Before the CRC: SOF and the 11 id bits and RTR/IDE/r0 are
    // 15 zeros -> stuff after bits 5, 10 and 15 (3 stuff bits; the last one is a 1). DLC 1000: the 1
    // joins that stuffed 1 (run 2), then 000 (run 3). The 64 data zeros extend that run: stuff after 2
    // more (4), then after every 5 of the remaining 62 zeros (12 more, 2 left over): 16. The CRC is
    // 0x145B = 001010001011011; its leading 00 makes a run of 4 with the 2 left over: no more stuffing.
    let frame = ClassicFrame::new(CanId::from_raw(0).unwrap(), &[0; 8]).unwrap();
    let (bits, n) = unstuffed_bits(&frame);
    assert_eq!(n, 98);
    assert_eq!(bits & 0x7FFF, 0x145B);
    assert_eq!(stuff_bits(bits, n), 16);
    assert_eq!(frame_bits(&frame), 98 + 16 + 13);
}

#[test]
fn alternating_frame_needs_no_stuffing_worked_by_hand() {
    // id 0x155 = 01010101010 after SOF 0: runs of 1 and 2 only; RTR/IDE/r0 000 (run 3); DLC 1000 (1,
    // then run 3); 0xAA = 10101010 repeated: runs of 1. CRC 0x3B9B = 011101110011011 after the last
    // data 0: longest run 3. So no stuff bit at all: 98 + 13 = 111 bit times.
    let frame = ClassicFrame::new(CanId::from_raw(0x155).unwrap(), &[0xAA; 8]).unwrap();
    let (bits, n) = unstuffed_bits(&frame);
    assert_eq!(bits & 0x7FFF, 0x3B9B);
    assert_eq!(stuff_bits(bits, n), 0);
    assert_eq!(frame_bits(&frame), 111);
}

#[test]
fn stuff_bits_count_runs_including_inserted_bits() {
    // 00000 1111 -> a stuffed 1 after the zeros joins the four ones: run of 5 -> second stuff bit.
    assert_eq!(stuff_bits(0b0_0000_1111, 9), 2);
    assert_eq!(stuff_bits(0b0000, 4), 0);
    assert_eq!(stuff_bits(0b11111, 5), 1);
}

#[test]
fn worst_case_matches_the_published_formula() {
    assert_eq!(worst_case_bits(0), 55);
    assert_eq!(worst_case_bits(1), 65);
    assert_eq!(worst_case_bits(8), 135);
}

#[test]
fn eleven_modules_at_100_hz_fit_half_the_bus() {
    let s = Schedule { modules: 11, control_hz: 100, heartbeat_hz: 10, bitrate: 1_000_000 };
    assert!(s.load() < 0.5, "load {}", s.load());
    // Every line is present: 1 sync, 3 group frames, 10 + 10 joint states, 11 body states per period.
    let frames: Vec<u32> = s.lines().iter().map(|l| l.frames_per_s).collect();
    assert_eq!(frames, [100, 300, 1000, 1000, 1100, 110]);
}

#[test]
fn group_torque_addresses_its_modules() {
    let g = GroupTorque {
        group: GroupIndex::of(ModuleId::new(6).unwrap()),
        torques: [Some(Fixed16::from_raw(1)), None, Some(Fixed16::from_raw(3)), None],
    };
    assert_eq!(g.group.first_module(), 5);
    assert_eq!(g.torque_for(ModuleId::new(5).unwrap()), Some(Fixed16::from_raw(1)));
    assert_eq!(g.torque_for(ModuleId::new(6).unwrap()), None);
    assert_eq!(g.torque_for(ModuleId::new(4).unwrap()), None);
    assert_eq!(g.torque_for(ModuleId::new(9).unwrap()), None);
}

#[test]
fn layouts_match_the_documented_bytes() {
    let m = Message::Setpoint(Setpoint {
        dest: Destination::Module(ModuleId::new(3).unwrap()),
        axis: Axis::Pitch,
        mode: Mode::Position,
        position: Fixed16::from_si(0.5).unwrap(),
        speed: Fixed16::from_si(-1.0).unwrap(),
        torque: Fixed16::ZERO,
    });
    let f = m.encode();
    assert_eq!(f.id().raw(), 5 << 6 | 3);
    assert_eq!(f.data(), [1, 3, 0x88, 0x13, 0x18, 0xFC, 0, 0]);
    assert_eq!(format!("{f:?}"), "143#0103881318FC0000");
}

#[test]
fn malformed_frames_give_typed_errors() {
    assert_eq!(Message::decode(0x800, &[]), Err(DecodeError::IdOutOfRange(0x800)));
    assert_eq!(Message::decode(16 << 6, &[]), Err(DecodeError::UnknownFunction(16)));
    assert_eq!(Message::decode(2 << 6 | 1, &[0]), Err(DecodeError::BadNode(1)));
    assert_eq!(Message::decode(2 << 6, &[]), Err(DecodeError::BadLength { min: 1, max: 1, got: 0 }));
    assert_eq!(Message::decode(3 << 6 | 16, &[0; 8]), Err(DecodeError::BadNode(16)));
    assert_eq!(Message::decode(6 << 6, &[0; 8]), Err(DecodeError::BadNode(0)));
    assert_eq!(
        Message::decode(5 << 6 | 1, &[2, 0, 0, 0, 0, 0, 0, 0]),
        Err(DecodeError::BadValue { field: "axis", value: 2 })
    );
    assert_eq!(Message::decode(5 << 6 | 1, &[0, 0, 1, 0, 0, 0, 0, 0]), Err(DecodeError::Reserved));
    let nan = f32::NAN.to_le_bytes();
    assert_eq!(
        Message::decode(10 << 6 | 1, &[1, 0, 0, nan[0], nan[1], nan[2], nan[3]]),
        Err(DecodeError::NotFinite)
    );
    assert_eq!(Message::decode(30 << 6 | 1, &[0; 8]), Err(DecodeError::WrongBus));
}

#[test]
fn an_axis_mask_is_built_from_the_axes_flagged() {
    assert_eq!(AxisMask::of(true, true), Some(AxisMask::BOTH));
    assert_eq!(AxisMask::of(true, false), Some(AxisMask::YAW));
    assert_eq!(AxisMask::of(false, true), Some(AxisMask::PITCH));
    assert_eq!(AxisMask::of(false, false), None);
}

/// The bits of `signal` in `data`, as the DBC reads them (little-endian, from bit `start`).
fn signal_bits(data: &[u8], signal: &layout::Signal) -> u64 {
    let mut word = [0u8; 8];
    word[..data.len()].copy_from_slice(data);
    (u64::from_le_bytes(word) >> signal.start) & ((1u64 << signal.bits) - 1)
}

/// The physical value of `signal` in `data`.
fn signal_value(data: &[u8], signal: &layout::Signal) -> f64 {
    let bits = signal_bits(data, signal);
    match signal.kind {
        layout::Kind::Unsigned => bits as f64 * signal.scale,
        layout::Kind::Signed => {
            let shift = 64 - u32::from(signal.bits);
            ((bits << shift) as i64 >> shift) as f64 * signal.scale
        }
        layout::Kind::Float => f64::from(f32::from_bits(bits as u32)),
    }
}

/// The bits a signal's physical value puts on the wire.
fn signal_raw(value: f64, signal: &layout::Signal) -> u64 {
    let mask = (1u64 << signal.bits) - 1;
    match signal.kind {
        layout::Kind::Float => u64::from((value as f32).to_bits()),
        _ => ((value / signal.scale).round() as i64 as u64) & mask,
    }
}

fn layout_of(msg: &Message) -> &'static layout::Layout {
    let id = msg.encode().id();
    layout::Layout::of(Function::from_code(id.function_code()).unwrap()).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4096))]

    /// The layout table reads every message's bytes as its typed fields do, and the signals it names
    /// rebuild those bytes: the DBC written from it decodes and encodes what the codec does.
    #[test]
    fn the_layout_table_reads_and_writes_what_the_codec_does(msg in message()) {
        let frame = msg.encode();
        let data = frame.data();
        let layout = layout_of(&msg);
        prop_assert!((usize::from(layout.min_len)..=usize::from(layout.len)).contains(&data.len()));
        let selector = layout.signals.iter().find(|s| s.mux == layout::Mux::Selector)
            .map(|s| signal_bits(data, s) as u8);
        let present: Vec<_> = layout.present(data.len(), selector).collect();
        let typed = msg.signals();
        prop_assert_eq!(
            present.iter().map(|s| s.name).collect::<Vec<_>>(),
            typed.iter().map(|v| v.name).collect::<Vec<_>>()
        );
        let mut rebuilt = 0u64;
        for (s, v) in present.iter().zip(&typed) {
            let read = signal_value(data, s);
            // Scaled counts may differ in the last place of an f64; a millionth of a count is that.
            let tolerance = if s.kind == layout::Kind::Float { 0.0 } else { s.scale * 1e-6 };
            prop_assert!((read - v.value).abs() <= tolerance, "{}: bytes say {read}, the message {}", s.name, v.value);
            rebuilt |= signal_raw(v.value, s) << s.start;
        }
        prop_assert_eq!(&rebuilt.to_le_bytes()[..data.len()], data);
    }
}

#[test]
fn every_robot_bus_function_has_one_layout_with_distinct_fitting_signals() {
    for code in 0..32 {
        let Ok(function) = Function::from_code(code) else { continue };
        let found = layout::LAYOUTS.iter().filter(|l| l.function == function).count();
        let plant = matches!(function, Function::PlantSensor | Function::PlantActuator);
        assert_eq!(found, usize::from(!plant), "{function:?}");
    }
    for l in layout::LAYOUTS {
        for (i, a) in l.signals.iter().enumerate() {
            assert!(a.fits(l.len.into()), "{}.{} overruns the frame", l.name, a.name);
            for b in &l.signals[i + 1..] {
                assert_ne!(a.name, b.name, "{}", l.name);
                let overlap = a.start < b.start + b.bits && b.start < a.start + a.bits;
                let exclusive =
                    matches!((a.mux, b.mux), (layout::Mux::When(x), layout::Mux::When(y)) if x != y);
                assert!(!overlap || exclusive, "{}: {} and {} share bits", l.name, a.name, b.name);
            }
        }
    }
}

#[test]
fn frame_names_say_whose_frame_it_is() {
    let name = |f, node| layout::Layout::of(f).unwrap().frame_name(node).to_string();
    assert_eq!(name(Function::JointStateYaw, 3), "JointStateYaw_M3");
    assert_eq!(name(Function::Heartbeat, 0), "Heartbeat_Brain");
    assert_eq!(name(Function::Setpoint, 0), "Setpoint_All");
    assert_eq!(name(Function::GroupTorque, 2), "GroupTorque_G2");
    assert_eq!(name(Function::Sync, 0), "Sync");
    let groups = layout::Layout::of(Function::GroupTorque).unwrap().nodes(11);
    assert_eq!(groups, 0..=2, "11 modules need groups 0, 1 and 2");
    assert_eq!(CanId::new(Function::Fault, 7).unwrap().frame_name().unwrap().to_string(), "Fault_M7");
    assert!(CanId::new(Function::PlantSensor, 1).unwrap().frame_name().is_none());
}

/// A minimal `embedded_can::Frame`, as a driver's would be.
#[derive(Debug, PartialEq)]
struct DriverFrame {
    id: embedded_can::Id,
    data: Vec<u8>,
    remote: bool,
}

impl embedded_can::Frame for DriverFrame {
    fn new(id: impl Into<embedded_can::Id>, data: &[u8]) -> Option<Self> {
        (data.len() <= 8).then(|| Self { id: id.into(), data: data.to_vec(), remote: false })
    }
    fn new_remote(id: impl Into<embedded_can::Id>, _dlc: usize) -> Option<Self> {
        Some(Self { id: id.into(), data: Vec::new(), remote: true })
    }
    fn is_extended(&self) -> bool {
        matches!(self.id, embedded_can::Id::Extended(_))
    }
    fn is_remote_frame(&self) -> bool {
        self.remote
    }
    fn id(&self) -> embedded_can::Id {
        self.id
    }
    fn dlc(&self) -> usize {
        self.data.len()
    }
    fn data(&self) -> &[u8] {
        &self.data
    }
}

proptest! {
    #[test]
    fn frames_cross_any_can_driver_unchanged(msg in message()) {
        let frame = msg.encode();
        let driver: DriverFrame = frame.to_can().unwrap();
        prop_assert_eq!(ClassicFrame::from_can(&driver), Some(frame));
    }
}

#[test]
fn extended_remote_and_oversized_driver_frames_are_not_the_protocols() {
    use embedded_can::{ExtendedId, Frame as _, StandardId};
    let extended = DriverFrame::new(ExtendedId::new(0x123).unwrap(), &[1]).unwrap();
    let remote = DriverFrame::new_remote(StandardId::new(0x123).unwrap(), 0).unwrap();
    assert_eq!(ClassicFrame::from_can(&extended), None);
    assert_eq!(ClassicFrame::from_can(&remote), None);
    let fd = FdFrame::new(CanId::from_raw(0x7C1).unwrap(), &[0; 12]).unwrap();
    assert_eq!(fd.to_can::<DriverFrame>(), None, "12 bytes do not fit a classic driver frame");
}

#[test]
fn the_session_hmac_is_rfc_4231s() {
    // RFC 4231 test case 2: key "Jefe" (HMAC pads a short key with zeros, as a 32-byte secret
    // holding it is), data "what do ya want for nothing?" in two parts.
    let mut key = [0u8; 32];
    key[..4].copy_from_slice(b"Jefe");
    let mac = crate::auth::hmac(&key, &[b"what do ya want ", b"for nothing?"]);
    let want = "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843";
    assert_eq!(mac.iter().map(|b| format!("{b:02x}")).collect::<String>(), want);
}

#[test]
fn a_tag_answers_one_module_one_nonce_and_one_length() {
    let robot = RobotSecret::DEVELOPMENT;
    let (m3, m4) = (ModuleId::new(3).unwrap(), ModuleId::new(4).unwrap());
    let secret = robot.module(m3);
    assert_ne!(secret, robot.module(m4), "each module has its own secret");
    let nonce = secret.nonce(7, 0);
    assert_ne!(nonce, secret.nonce(7, 1), "a new request, a new nonce");
    assert_ne!(nonce, secret.nonce(8, 0), "a new boot salt, a new nonce");
    let tag = secret.tag(m3, &nonce, 5);
    assert!(tags_match(&tag, &secret.tag(m3, &nonce, 5)));
    assert!(!tags_match(&tag, &secret.tag(m3, &nonce, 6)), "the length is signed");
    assert!(!tags_match(&tag, &secret.tag(m3, &secret.nonce(7, 1), 5)), "the nonce is signed");
    assert!(!tags_match(&tag, &robot.module(m4).tag(m3, &nonce, 5)), "another module's secret");
}

#[test]
fn a_module_is_at_its_index_in_a_list_head_first() {
    assert_eq!(ModuleId::HEAD.index(), 0);
    assert_eq!(ModuleId::at_index(0), Some(ModuleId::HEAD));
    for m in 1..=NODE_MAX {
        let id = ModuleId::new(m).unwrap();
        assert_eq!(ModuleId::at_index(id.index()), Some(id));
    }
    assert_eq!(ModuleId::at_index(usize::from(NODE_MAX)), None, "module 64 does not exist");
}
