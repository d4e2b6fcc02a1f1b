//! The body seen from above (`top.gif`: the commanded course, a half-metre grid, the modules
//! and their wheels) and from the side (`side.gif`: the ground and the body's height, for
//! postures), ten frames a second of sim time, played in real time. The view follows the centre
//! of mass; a bar along the bottom shows how far through the run a frame is.
//!
//! plotters draws each frame into an RGB buffer; every pixel then maps to the nearest of the
//! few colours drawn, so a frame is a handful of flat colours that GIF's LZW packs small.

use std::fs::File;
use std::io::BufWriter;

use plotters::prelude::*;
use snake_sim::{Vector, wheel_contacts};

use super::{Frame, Level, Recorder};

/// Frames per second of sim time; played back at the same rate.
pub const FPS: f64 = 10.0;

/// Which way the camera looks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// Down onto the ground plane.
    Top,
    /// Along the ground, from the robot's right.
    Side,
}

impl View {
    /// Both views.
    pub const ALL: [View; 2] = [View::Top, View::Side];

    /// The file it goes to.
    pub fn file(self) -> &'static str {
        match self {
            View::Top => "top.gif",
            View::Side => "side.gif",
        }
    }

    /// Width and height, px.
    pub fn size(self) -> (u32, u32) {
        match self {
            View::Top => (480, 320),
            View::Side => (480, 160),
        }
    }
}

const WHITE_: RGBColor = RGBColor(255, 255, 255);
const GRID: RGBColor = RGBColor(225, 225, 225);
const COURSE: RGBColor = RGBColor(90, 160, 90);
const BODY: RGBColor = RGBColor(70, 110, 170);
const HEAD: RGBColor = RGBColor(200, 60, 40);
const FAULTED: RGBColor = RGBColor(240, 150, 20);
const WHEEL: RGBColor = RGBColor(40, 40, 40);
/// Every colour a frame uses, in palette order.
const PALETTE: [RGBColor; 7] = [WHITE_, GRID, COURSE, BODY, HEAD, FAULTED, WHEEL];

/// Metres to pixels and back, for one frame: the view centred on `centre`.
struct Camera {
    view: View,
    centre: (f32, f32),
    px_per_m: f32,
}

impl Camera {
    fn px(&self, x: f32, y_or_z: f32) -> (i32, i32) {
        let (w, h) = self.view.size();
        let (u, v) = match self.view {
            View::Top => (x - self.centre.0, y_or_z - self.centre.1),
            // The ground a fifth of the way up.
            View::Side => (x - self.centre.0, y_or_z - 0.3 * h as f32 / self.px_per_m),
        };
        ((w as f32 / 2.0 + u * self.px_per_m) as i32, (h as f32 / 2.0 - v * self.px_per_m) as i32)
    }
}

/// The frames a view shows: one every 1/FPS s of sim time.
pub fn frames(recorder: &Recorder) -> Vec<&Frame> {
    let mut next = f64::NEG_INFINITY;
    recorder
        .frames
        .iter()
        .filter(|f| {
            let keep = f.time >= next - 1e-9;
            if keep {
                next = f.time + 1.0 / FPS;
            }
            keep
        })
        .collect()
}

/// Writes `view` of `recorder` to `path`.
pub fn write(
    recorder: &Recorder,
    view: View,
    path: &std::path::Path,
) -> Result<(), Box<dyn std::error::Error>> {
    let (w, h) = view.size();
    let palette: Vec<u8> = PALETTE.iter().flat_map(|c| [c.0, c.1, c.2]).collect();
    let mut gif = gif::Encoder::new(BufWriter::new(File::create(path)?), w as u16, h as u16, &palette)?;
    gif.set_repeat(gif::Repeat::Infinite)?;
    let spec = &recorder.spec;
    // The whole body and a margin fit across.
    let span = (1.6 * spec.modules as f32 * spec.link_length).max(3.0);
    let px_per_m = w as f32 / span;
    let frames = frames(recorder);
    let end = recorder.frames.last().map_or(1.0, |f| f.time).max(1e-9);
    let course = recorder.course_points();
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    for frame in frames {
        let camera = Camera { view, centre: frame.centre(), px_per_m };
        draw(&mut rgb, recorder, frame, &camera, &course, frame.time / end)?;
        let indexed: Vec<u8> = rgb.chunks_exact(3).map(nearest).collect();
        let mut out = gif::Frame::from_indexed_pixels(w as u16, h as u16, indexed, None);
        out.delay = (100.0 / FPS).round() as u16;
        gif.write_frame(&out)?;
    }
    Ok(())
}

/// The palette index nearest `rgb`.
fn nearest(rgb: &[u8]) -> u8 {
    let d = |c: &RGBColor| {
        let [r, g, b] = [rgb[0], rgb[1], rgb[2]].map(i32::from);
        (r - i32::from(c.0)).pow(2) + (g - i32::from(c.1)).pow(2) + (b - i32::from(c.2)).pow(2)
    };
    PALETTE.iter().enumerate().min_by_key(|(_, c)| d(c)).map_or(0, |(i, _)| i as u8)
}

fn draw(
    rgb: &mut [u8],
    recorder: &Recorder,
    frame: &Frame,
    camera: &Camera,
    course: &[(f32, f32)],
    done: f64,
) -> Result<(), Box<dyn std::error::Error>> {
    let (w, h) = camera.view.size();
    let root = BitMapBackend::with_buffer(rgb, (w, h)).into_drawing_area();
    root.fill(&WHITE_)?;
    let spec = &recorder.spec;
    match camera.view {
        View::Top => {
            // A half-metre grid, fixed to the ground: it shows the body moving over it.
            let (x0, y0) = (camera.centre.0 - 4.0, camera.centre.1 - 4.0);
            for k in 0..=16 {
                let x = (x0 / 0.5).floor() * 0.5 + 0.5 * k as f32;
                let y = (y0 / 0.5).floor() * 0.5 + 0.5 * k as f32;
                root.draw(&PathElement::new(vec![camera.px(x, y0), camera.px(x, y0 + 8.0)], GRID))?;
                root.draw(&PathElement::new(vec![camera.px(x0, y), camera.px(x0 + 8.0, y)], GRID))?;
            }
            let line: Vec<_> = course.iter().map(|&(x, y)| camera.px(x, y)).collect();
            root.draw(&PathElement::new(line, COURSE.stroke_width(2)))?;
        }
        View::Side => {
            let ground = (camera.centre.0 - 4.0, camera.centre.0 + 4.0);
            root.draw(&PathElement::new(
                vec![camera.px(ground.0, 0.0), camera.px(ground.1, 0.0)],
                COURSE.stroke_width(2),
            ))?;
        }
    }
    let faulted = faulted_modules(recorder, frame.time);
    let width = ((spec.diameter * camera.px_per_m) as u32).max(3);
    for (m, module) in frame.modules.iter().enumerate() {
        let axis = module.rotation * Vector::X * (0.45 * spec.link_length);
        let (front, back) = (module.position + axis, module.position - axis);
        let colour = if m == 0 {
            HEAD
        } else if faulted.contains(&(m + 1)) {
            FAULTED
        } else {
            BODY
        };
        let (a, b) = match camera.view {
            View::Top => (camera.px(front.x, front.y), camera.px(back.x, back.y)),
            View::Side => (camera.px(front.x, front.z), camera.px(back.x, back.z)),
        };
        root.draw(&PathElement::new(vec![a, b], colour.stroke_width(width)))?;
        for c in wheel_contacts(spec) {
            let hub = module.position + module.rotation * Vector::new(c.x, c.y, c.z + spec.wheel_radius);
            let p = match camera.view {
                View::Top => camera.px(hub.x, hub.y),
                View::Side => camera.px(hub.x, hub.z),
            };
            let r = ((spec.wheel_radius * camera.px_per_m) as i32).max(2);
            root.draw(&Circle::new(p, r, WHEEL.filled()))?;
        }
    }
    let bar = (f64::from(w) * done.clamp(0.0, 1.0)) as i32;
    root.draw(&Rectangle::new([(0, h as i32 - 4), (bar, h as i32)], BODY.filled()))?;
    root.present()?;
    Ok(())
}

/// The modules (1-based) with a joint whose fault latched by `time`.
fn faulted_modules(recorder: &Recorder, time: f64) -> Vec<usize> {
    recorder
        .events
        .iter()
        .filter(|e| e.level == Level::Warn && e.time <= time)
        .filter_map(|e| e.path.strip_prefix("joints/")?.split('/').next()?.parse().ok())
        .collect()
}
