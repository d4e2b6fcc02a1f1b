//! The brain image: the `snake_brain::Brain` state machine at 100 Hz with the N = 11 policy from
//! flash (`policy/n11_h64.blob`, checked by `Brain::load_policy` at boot exactly as the SIL and the
//! tests check it, its signature first). A blob that fails a check leaves the brain on the serpenoid.
//!
//! One loop, two events: the control period (a ticker) runs `Brain::on_period_with`, feeds the
//! independent watchdog and sends what the brain queued; a received CAN frame goes to
//! `Brain::on_frame`. A policy uploaded over the bus (a `PolicyBlob` transfer into the brain's
//! 24 KiB inbox) replaces the running one once its signature checks out (docs/security.md).
#![no_std]
#![no_main]

use defmt_rtt as _;
use embassy_executor::Spawner;
use embassy_stm32::wdg::IndependentWatchdog;
use embassy_time::{Duration, Ticker};
use panic_probe as _;
use snake_brain::{Brain, BrainConfig, Serpenoid, Steering};
use snake_policy::PolicyKey;
use snake_stm32g474::bus::Event;
use snake_stm32g474::{board, bus};

/// Modules of the robot this image drives.
const MODULES: u8 = 11;
/// Control periods per second: the policy and robot-bus state rate (docs/ARCHITECTURE.md).
const CONTROL_HZ: u64 = 100;
/// The policy, made by `snake quantize` and signed (see docs/mcu.md).
static POLICY: &[u8] = include_bytes!("../../policy/n11_h64.blob");
/// The key a policy must be signed with. This image trusts the development key; a robot's own is
/// `snake keygen`'s `policy.pub` (docs/security.md).
const POLICY_KEY: PolicyKey = PolicyKey::DEVELOPMENT;
/// Weight-store entries of an N = 11 actor with 64x64 hidden layers: rows padded to 8 values,
/// 64 x 64 + 64 x 64 + 10 x 64 (a larger policy is refused with `NoRoom`).
const STORE: usize =
    64 * (6 * MODULES as usize - 3).next_multiple_of(8) + 64 * 64 + 64 * (MODULES as usize - 1);
/// The safe gait: host-sim's default serpenoid (30 deg, 0.33 Hz, 60 deg lag).
const GAIT: Serpenoid =
    Serpenoid { amplitude_deg: 30.0, frequency_hz: 0.33, phase_lag_deg: 60.0, offset_deg: 0.0 };
/// Periods without a joint state after which a module counts as lost.
const LOST_AFTER: u32 = 5;
/// Longest wait for a CAN mailbox before a frame is dropped: a fraction of the period.
const TX_WAIT: Duration = Duration::from_micros(1000);
/// The watchdog resets the chip when five periods in a row are missed.
const WATCHDOG_US: u32 = 50_000;

#[embassy_executor::main]
async fn main(_spawner: Spawner) {
    let p = embassy_stm32::init(board::config());
    let (mut tx, mut rx) = bus::start(p.FDCAN1, p.PA11, p.PA12, TX_WAIT);
    let mut brain = Brain::new(BrainConfig {
        modules: MODULES,
        // The flash policy is the dense 11-module one: the chain is the one it was trained for.
        discover: false,
        gait: GAIT,
        lost_after: LOST_AFTER,
        steering: Some(Steering::default()),
        policy_key: POLICY_KEY,
        // The development secret, which is public; a robot's own is provisioned (docs/security.md).
        robot_secret: snake_protocol::auth::RobotSecret::DEVELOPMENT,
        body: snake_brain::BodyGeometry::default(),
    });
    let mut store = [0i16; STORE];
    let mut watchdog = IndependentWatchdog::new(p.IWDG, WATCHDOG_US);
    watchdog.unleash();
    let mut ticker = Ticker::every(Duration::from_hz(CONTROL_HZ));
    let mut period: u32 = 0;
    let mut from_bus = false;
    // One pass per policy: the one in flash at boot, then each signed upload. A pass ends when an
    // upload's signature checks out; its policy (borrowing the store) is dropped with the pass, and
    // the next loads into the same store. A refused upload never ends it: the robot keeps its policy.
    loop {
        let loaded = if from_bus {
            brain.load_received(&mut store)
        } else {
            Some(brain.load_policy(POLICY, &mut store))
        };
        let policy = match loaded {
            Some(Ok(policy)) => {
                defmt::info!("policy loaded: {} multiply-accumulates per period", policy.macs());
                Some(policy)
            }
            Some(Err(e)) => {
                defmt::error!("policy refused (error {}): serpenoid only", e as u8);
                None
            }
            None => None,
        };
        loop {
            match bus::next(&mut ticker, &mut rx).await {
                Event::Tick => {
                    brain.on_period_with(period as f32 / CONTROL_HZ as f32, policy.as_ref());
                    period = period.wrapping_add(1);
                    watchdog.pet();
                    tx.flush(|| brain.poll_transmit()).await;
                }
                Event::Frame(frame) => brain.on_frame(&frame),
            }
            match brain.check_received() {
                Some(Ok(())) => break,
                Some(Err(e)) => {
                    defmt::warn!("uploaded policy refused (error {}): keeping the running one", e as u8)
                }
                None => {}
            }
        }
        from_bus = true;
    }
}
