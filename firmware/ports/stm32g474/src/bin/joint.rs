//! The joint module image: both joints of one module, a `snake_joint::Node` on the robot bus.
//!
//! One loop, two events. A 1 kHz ticker (the SIL's physics step, so the node's `dt` and its
//! filters are the ones tested) reads both encoders and current senses into the plant-link sensor
//! frame the node takes in SIL, runs its control tick, drives both motors with the torques of the
//! actuator frame it answers, feeds the independent watchdog and sends what the node queued. A
//! received CAN frame goes to `Node::on_frame`. The fault LED shows the node's latched faults.
#![no_std]
#![no_main]

use defmt_rtt as _;
use embassy_executor::Spawner;
use embassy_stm32::Peri;
use embassy_stm32::adc::{Adc, AdcChannel, AdcConfig};
use embassy_stm32::gpio::{AnyPin, Level, Output, OutputType, Speed};
use embassy_stm32::rng::{self, Rng};
use embassy_stm32::time::khz;
use embassy_stm32::timer::low_level::CountingMode;
use embassy_stm32::timer::qei::{self, Qei};
use embassy_stm32::timer::simple_pwm::{PwmPin, SimplePwm};
use embassy_stm32::wdg::IndependentWatchdog;
use embassy_stm32::{bind_interrupts, peripherals};
use embassy_time::{Duration, Ticker};
use panic_probe as _;
use snake_drivers::{Encoder, MotorDriver, MotorModel};
use snake_joint::{JointConfig, Node, NodeConfig, Sensor};
use snake_protocol::Axis;
use snake_protocol::auth::RobotSecret;
use snake_stm32g474::bus::Event;
use snake_stm32g474::encoder::quadrature;
use snake_stm32g474::motor::bridge;
use snake_stm32g474::{board, bus, node_id};

/// Control ticks per second.
const TICK_HZ: u64 = 1000;
/// Seconds per tick.
const DT: f32 = 1.0 / TICK_HZ as f32;
/// Longest wait for a CAN mailbox before a frame is dropped: a fraction of the period.
const TX_WAIT: Duration = Duration::from_micros(200);
/// The watchdog resets the chip when the loop misses 20 ticks in a row.
const WATCHDOG_US: u32 = 20_000;
/// Winding resistance: at the joint firmware's default 0.5 N m/A, 6.5 N m is 13 A and 13 V.
const RESISTANCE_OHM: f32 = 1.0;
/// The motor pack.
const BUS_V: f32 = 24.0;
/// PWM frequency, above hearing.
const PWM_KHZ: u32 = 20;

/// The robot's configuration secret, whose module share this image holds: the development one,
/// which is public; a robot's own is provisioned like the node id (docs/security.md).
const ROBOT_SECRET: RobotSecret = RobotSecret::DEVELOPMENT;

bind_interrupts!(
    /// The RNG's interrupt, serviced by embassy's driver.
    struct RngIrqs {
        RNG => rng::InterruptHandler<peripherals::RNG>;
    }
);

#[embassy_executor::main]
async fn main(_spawner: Spawner) {
    let p = embassy_stm32::init(board::config());
    let id = node_id::read(p.FLASH);
    defmt::info!("joint module {}", id.get());

    let joint = JointConfig::default();
    let motor =
        MotorModel { torque_constant: joint.torque_constant, resistance_ohm: RESISTANCE_OHM, bus_v: BUS_V };
    let qei = qei::Config::default();
    let mut yaw_encoder = quadrature(Qei::new(p.TIM3, p.PA6, p.PA7, qei));
    let mut pitch_encoder = quadrature(Qei::new(p.TIM4, p.PB6, p.PB7, qei));

    let pwm = SimplePwm::new(
        p.TIM1,
        Some(PwmPin::new(p.PA8, OutputType::PushPull)),
        Some(PwmPin::new(p.PA9, OutputType::PushPull)),
        None,
        None,
        khz(PWM_KHZ),
        CountingMode::EdgeAlignedUp,
    );
    let pwm = pwm.split();
    let out = |pin: Peri<'static, AnyPin>| Output::new(pin, Level::Low, Speed::Low);
    let mut yaw_motor = bridge(
        motor,
        pwm.ch1,
        out(p.PB0.into()),
        out(p.PB1.into()),
        Adc::new(p.ADC1, AdcConfig::default()),
        p.PA0.degrade_adc(),
    );
    let mut pitch_motor = bridge(
        motor,
        pwm.ch2,
        out(p.PC0.into()),
        out(p.PC1.into()),
        Adc::new(p.ADC2, AdcConfig::default()),
        p.PA1.degrade_adc(),
    );
    let mut fault_led = Output::new(p.PA5, Level::Low, Speed::Low);

    let (mut tx, mut rx) = bus::start(p.FDCAN1, p.PA11, p.PA12, TX_WAIT);
    // A fresh random salt each boot keeps one boot's session challenges from coming back.
    let boot_salt = Rng::new(p.RNG, RngIrqs).next_u64();
    let secret = ROBOT_SECRET.module(id);
    let mut node = Node::new(NodeConfig { id, dt: DT, heartbeat_s: 0.1, secret, boot_salt }, joint);

    let mut watchdog = IndependentWatchdog::new(p.IWDG, WATCHDOG_US);
    watchdog.unleash();
    let mut ticker = Ticker::every(Duration::from_hz(TICK_HZ));
    loop {
        match bus::next(&mut ticker, &mut rx).await {
            Event::Tick => {
                let yaw = sense(&mut yaw_encoder, &mut yaw_motor);
                let pitch = sense(&mut pitch_encoder, &mut pitch_motor);
                let [yaw_torque, pitch_torque] = node.tick([yaw, pitch]);
                yaw_motor.drive(yaw_torque, yaw.map_or(0.0, |s| s.speed));
                pitch_motor.drive(pitch_torque, pitch.map_or(0.0, |s| s.speed));
                watchdog.pet();
                let faulted = Axis::ALL.iter().any(|&axis| !node.joint(axis).faults().is_empty());
                fault_led.set_level(Level::from(faulted));
                tx.flush(|| node.poll_transmit()).await;
            }
            Event::Frame(frame) => node.on_frame(&frame),
        }
    }
}

/// One joint's readings as the plant link carries them in SIL: the node takes the same frame.
fn sense(encoder: &mut impl Encoder, motor: &mut impl MotorDriver) -> Option<Sensor> {
    let (angle, speed) = encoder.sample(DT)?;
    Some(Sensor { angle, speed, current: motor.current() })
}
