//! The serpenoid keeps to the commanded line: the brain's line-of-sight steering through the joint
//! offset (`snake_brain::Steering`, docs/sil.md) holds the centre of mass within 0.3 m of the line
//! over 20 s, on the four surfaces, for N = 5 to 11, on both ground models. Without it the same runs
//! drift up to 1.5 m.

use snake_sil::{Sil, SilConfig};
use snake_sim::{GroundModel, SurfaceChoice};

const SURFACES: [&str; 4] = ["training", "unseen-1", "unseen-2", "unseen-3"];

/// The widest the centre of mass strays from the line over 20 s, m, and the distance along it.
fn widest(ground: GroundModel, surface: &str, modules: usize) -> (f32, f32) {
    let mut cfg = SilConfig::new(modules);
    cfg.spec.ground = ground;
    cfg.spec.surface = SurfaceChoice::Named(surface.into());
    let mut sil = Sil::new(cfg).unwrap();
    let start = sil.sim().centre_of_mass();
    let mut widest = 0.0f32;
    while sil.sim().time() < 20.0 {
        sil.step().unwrap();
        widest = widest.max((sil.sim().centre_of_mass().y - start.y).abs());
    }
    (widest, sil.sim().centre_of_mass().x - start.x)
}

fn keeps_to_the_line(ground: GroundModel) {
    for surface in SURFACES {
        for modules in [5, 8, 11] {
            let (off, along) = widest(ground, surface, modules);
            println!("{ground:?} {surface} N {modules}: {along:.2} m along, at most {off:.3} m off the line");
            assert!(off <= 0.3, "{ground:?} {surface} N {modules}: {off:.3} m off the line");
            assert!(along > 3.0, "{ground:?} {surface} N {modules}: only {along:.2} m along the line");
        }
    }
}

#[test]
fn the_serpenoid_keeps_to_the_line_on_the_fast_ground() {
    keeps_to_the_line(GroundModel::Fast);
}

#[test]
fn the_serpenoid_keeps_to_the_line_on_wheels() {
    keeps_to_the_line(GroundModel::Wheels);
}
