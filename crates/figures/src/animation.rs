//! An animated GIF of the platform moving through a trajectory log: the base hexagon, the
//! moving platform and the six legs seen from a fixed oblique camera, each leg coloured by
//! its force on a diverging scale, with the time stamped on every frame and, on request,
//! the reference pose drawn as a dashed ghost.
//!
//! A run that stopped early (a `PARTIAL` marker beside its log) ends on its last row, held
//! for [`STOP_HOLD`] × 10 ms, framed in red and labelled `stopped: <reason>`.
//!
//! The log is read by its one reader (`stewart_sim::log_reader`), by header names (`t`,
//! `q_x … q_psi`, `tau_1 … tau_6`, and `ref_x … ref_psi` for the ghost). Frames are drawn with plotters into an RGB buffer at twice the
//! output size, averaged down (anti-aliasing) and mapped to one fixed 256-colour palette,
//! so the same log always gives the same bytes.

use std::borrow::Cow;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use stewart_kinematics::{Geometry, Vector3, rotation};
use stewart_sim::data_file::DataError;
use stewart_sim::log_reader::{TrajectoryReader, group};
use stewart_sim::run_dir::{CONFIG, PARTIAL};

use super::FigureError;
use super::style;

/// The most frames one animation may have; a longer log needs a larger `every`.
pub const MAX_FRAMES: usize = 2000;

/// Highest frame rate, frames per second (a GIF delay is at least 2 × 10 ms in browsers).
pub const MAX_FPS: f64 = 50.0;

/// Lowest frame rate, frames per second.
pub const MIN_FPS: f64 = 1.0;

/// How long the last frame of a stopped run is shown, 10 ms units (at least).
pub const STOP_HOLD: u16 = 200;

/// Colour of the stop mark: a pure red of the palette's colour cube, so that the palette
/// (and every animation's bytes) is the same with or without it.
const STOP: RGBColor = RGBColor(204, 0, 0);

/// Default size of the animation, px.
pub const DEFAULT_SIZE: (u32, u32) = (800, 600);

/// Frames are drawn this many times larger in each direction, then averaged down.
const SUPERSAMPLE: u32 = 2;

/// Number of distinct leg colours on the force scale (odd, so zero has its own).
const FORCE_LEVELS: usize = 21;

/// Anchors of the diverging force scale, from −range (blue) through zero (light grey) to
/// +range (red).
const FORCE_ANCHORS: [(u8, u8, u8); 5] = [
    (44, 72, 180),
    (128, 168, 240),
    (214, 214, 214),
    (240, 150, 116),
    (178, 18, 38),
];

/// Colour of the base plate.
const BASE_FILL: RGBColor = RGBColor(226, 226, 230);
/// Outline of the base plate and the joints.
const EDGE: RGBColor = RGBColor(55, 55, 62);
/// Floor grid lines.
const GRID: RGBColor = RGBColor(232, 232, 236);
/// The platform's outline; its fill is the same colour, mostly transparent.
const PLATFORM: RGBColor = RGBColor(31, 94, 160);
/// Opacity of the platform's fill.
const PLATFORM_FILL_OPACITY: f64 = 0.28;
/// Opacity of the platform's shadow on the floor.
const SHADOW_OPACITY: f64 = 0.10;
/// The reference ghost's dashes.
const GHOST: RGBColor = RGBColor(20, 20, 20);

/// Text sizes at the output size, px: title, time stamp, colour-bar labels.
const TITLE_SIZE: u32 = 20;
const TIME_SIZE: u32 = 20;
const LABEL_SIZE: u32 = 14;

/// Camera direction: azimuth about z from the x axis and elevation above the base plane.
const CAMERA_AZIMUTH_DEG: f64 = -58.0;
const CAMERA_ELEVATION_DEG: f64 = 24.0;
/// Camera distance from the scene centre in scene radii (larger = flatter perspective).
const CAMERA_DISTANCE: f64 = 5.0;

/// How an animation is drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct AnimationOptions {
    /// Playback rate, frames per second, in [`MIN_FPS`, `MAX_FPS`].
    pub fps: f64,
    /// Draw every N-th log row; `None` = the row step that plays the run in real time at
    /// `fps`, round(1 / (fps · dt)).
    pub every: Option<usize>,
    /// Draw the reference pose (`ref_*` columns) as a dashed ghost, and print the position
    /// and Euler-angle errors (Euclidean norms of q − ref) under the time.
    pub reference: bool,
    /// The leg-force colour scale spans ±this, N; `None` = ±max |τᵢ| over the whole log,
    /// rounded up to 1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6 or 8 times a power of ten.
    pub force_range: Option<f64>,
    /// Output size, px (each in 200..=2000).
    pub size: (u32, u32),
    /// A title drawn in the top-left corner, e.g. the run's name.
    pub title: Option<String>,
}

impl Default for AnimationOptions {
    fn default() -> Self {
        Self {
            fps: 25.0,
            every: None,
            reference: false,
            force_range: None,
            size: DEFAULT_SIZE,
            title: None,
        }
    }
}

/// What [`write_animation`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct AnimationInfo {
    /// Number of frames.
    pub frames: usize,
    /// Log rows per frame.
    pub every: usize,
    /// Delay between frames, 10 ms units.
    pub delay: u16,
    /// Size of each frame, px.
    pub size: (u32, u32),
    /// The colour scale spans ±this force, N.
    pub force_range: f64,
    /// The label of the stop on the last frame, for a run that stopped early.
    pub stopped: Option<String>,
}

/// Writes the animated GIF of the log `log` of a platform with `geometry` to `out`.
pub fn write_animation(
    log: &Path,
    geometry: &Geometry,
    options: &AnimationOptions,
    out: &Path,
) -> Result<AnimationInfo, FigureError> {
    check_options(options)?;
    crate::style::use_bundled_font(out)?;
    let stopped = stop_beside(log).map(|r| format!("stopped: {}", crate::stop::stop_label(&r)));
    let samples = read_log(log, options, stopped.is_some())?;
    let force_range = match options.force_range {
        Some(f) => f,
        None if samples.max_force > 0.0 => nice_range(samples.max_force),
        None => 1.0,
    };
    let scene = Scene::new(geometry, &samples.frames, options);
    let delay = (100.0 / options.fps).round() as u16;
    let ending = Ending {
        stopped: stopped.as_deref(),
        delay,
    };
    encode(&scene, &samples.frames, options, force_range, ending, out)?;
    Ok(AnimationInfo {
        frames: samples.frames.len(),
        every: samples.every,
        delay,
        size: options.size,
        force_range,
        stopped,
    })
}

/// The reason in the `PARTIAL` marker beside `log`, if its run stopped early.
fn stop_beside(log: &Path) -> Option<String> {
    let dir = log.parent().filter(|d| !d.as_os_str().is_empty());
    std::fs::read_to_string(dir.unwrap_or(Path::new(".")).join(PARTIAL)).ok()
}

/// How an animation ends: the frame delay, and the label of the stop if the run stopped.
#[derive(Clone, Copy, Debug)]
struct Ending<'a> {
    stopped: Option<&'a str>,
    delay: u16,
}

fn check_options(options: &AnimationOptions) -> Result<(), FigureError> {
    let invalid = |option, reason: String| Err(FigureError::InvalidOption { option, reason });
    if !(options.fps.is_finite() && (MIN_FPS..=MAX_FPS).contains(&options.fps)) {
        return invalid(
            "fps",
            format!("{} is not in [{MIN_FPS}, {MAX_FPS}]", options.fps),
        );
    }
    if options.every == Some(0) {
        return invalid("every", "must be at least 1".into());
    }
    if let Some(f) = options.force_range
        && !(f.is_finite() && f > 0.0)
    {
        return invalid("force_range", format!("{f} is not a positive force"));
    }
    let (w, h) = options.size;
    if !(200..=2000).contains(&w) || !(200..=2000).contains(&h) {
        return invalid("size", format!("{w}x{h} is not within 200..=2000 px"));
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// The log

/// One drawn instant of the log.
#[derive(Clone, Debug, PartialEq)]
struct Sample {
    t: f64,
    q: [f64; 6],
    reference: Option<[f64; 6]>,
    tau: [f64; 6],
}

/// The rows of the log that become frames.
struct Samples {
    frames: Vec<Sample>,
    every: usize,
    /// max |τᵢ| over every row of the log, not only the drawn ones.
    max_force: f64,
}

fn bad_input(path: &Path, reason: String) -> FigureError {
    FigureError::BadInput {
        path: path.to_path_buf(),
        reason,
    }
}

/// Reads the rows that become frames, and max |τᵢ| over all rows, through the log's one
/// reader: the columns an animation needs must be there and finite, and t must increase.
/// With `last`, the last row is a frame too (the instant a stopped run ends).
fn read_log(path: &Path, options: &AnimationOptions, last: bool) -> Result<Samples, FigureError> {
    let data = |e: DataError| bad_input(path, e.message_at());
    let mut reader = TrajectoryReader::open(path).map_err(data)?;
    let mut needed = vec!["t".to_string()];
    needed.extend(group("q", false));
    needed.extend(group("tau", true));
    if options.reference {
        needed.extend(group("ref", false));
    }
    let why = if options.reference {
        "an animation needs t, q_*, tau_1..tau_6 and ref_*"
    } else {
        "an animation needs t, q_*, tau_1..tau_6"
    };
    reader.require_finite(&needed, why).map_err(data)?;
    let mut frames = Vec::new();
    let mut every = options.every;
    let mut max_force = 0.0f64;
    let mut first_t = None;
    let mut row_index = 0usize;
    let mut final_row = None;
    while let Some(row) = reader.next_row().map_err(data)? {
        max_force = row.tau.iter().fold(max_force, |m, v| m.max(v.abs()));
        // The real-time row step is known once the second row gives dt.
        let step = match (every, first_t) {
            (Some(n), _) => n,
            (None, None) => {
                first_t = Some(row.t);
                1
            }
            (None, Some(t0)) => {
                let n = real_time_every(options.fps, row.t - t0);
                every = Some(n);
                n
            }
        };
        if row_index % step == 0 {
            if frames.len() == MAX_FRAMES {
                return Err(bad_input(
                    path,
                    format!(
                        "more than {MAX_FRAMES} frames at every = {step}; pass a larger --every"
                    ),
                ));
            }
            frames.push(Sample {
                t: row.t,
                q: row.q,
                reference: options.reference.then_some(row.reference),
                tau: row.tau,
            });
        } else if last {
            final_row = Some(Sample {
                t: row.t,
                q: row.q,
                reference: options.reference.then_some(row.reference),
                tau: row.tau,
            });
        }
        row_index += 1;
    }
    if let Some(sample) = final_row.filter(|s| frames.last().is_some_and(|f| f.t < s.t)) {
        if frames.len() == MAX_FRAMES {
            frames.pop();
        }
        frames.push(sample);
    }
    if frames.is_empty() {
        return Err(bad_input(path, "the log has no rows".into()));
    }
    Ok(Samples {
        frames,
        every: every.unwrap_or(1),
        max_force,
    })
}

/// Log rows per frame so that `fps` frames per second play `dt`-spaced rows in real time.
fn real_time_every(fps: f64, dt: f64) -> usize {
    let n = (1.0 / (fps * dt)).round();
    if n.is_finite() && n >= 1.0 {
        n.min(1e9) as usize
    } else {
        1
    }
}

// ---------------------------------------------------------------------------------------
// The camera and the scene

/// A pinhole camera at a fixed position looking at the scene centre.
#[derive(Clone, Debug)]
struct Camera {
    eye: Vector3<f64>,
    forward: Vector3<f64>,
    right: Vector3<f64>,
    up: Vector3<f64>,
    /// Image-plane units to pixels, and the pixel of the image-plane origin.
    scale: f64,
    centre: (f64, f64),
}

impl Camera {
    /// A camera looking at `target` from `distance` along the fixed oblique direction.
    fn looking_at(target: Vector3<f64>, distance: f64) -> Self {
        let (az, el) = (
            CAMERA_AZIMUTH_DEG.to_radians(),
            CAMERA_ELEVATION_DEG.to_radians(),
        );
        let towards_eye = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        let forward = -towards_eye;
        let right = forward.cross(&Vector3::z()).normalize();
        let up = right.cross(&forward);
        Self {
            eye: target + distance * towards_eye,
            forward,
            right,
            up,
            scale: 1.0,
            centre: (0.0, 0.0),
        }
    }

    /// Image-plane coordinates (right, up) of a point, before scaling to pixels.
    fn image(&self, p: &Vector3<f64>) -> (f64, f64) {
        let d = p - self.eye;
        let depth = d.dot(&self.forward);
        (d.dot(&self.right) / depth, d.dot(&self.up) / depth)
    }

    /// Pixel coordinates of a point (y down), at the render size.
    fn pixel(&self, p: &Vector3<f64>) -> (f64, f64) {
        let (u, v) = self.image(p);
        (
            self.centre.0 + self.scale * u,
            self.centre.1 - self.scale * v,
        )
    }

    /// Distance of a point in front of the camera.
    fn depth(&self, p: &Vector3<f64>) -> f64 {
        (p - self.eye).dot(&self.forward)
    }

    /// Scales and centres the image so that every point fits the pixel box `(x0, y0, x1, y1)`.
    fn fit<'a>(
        &mut self,
        points: impl Iterator<Item = &'a Vector3<f64>>,
        area: (f64, f64, f64, f64),
    ) {
        let (mut u0, mut u1, mut v0, mut v1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in points {
            let (u, v) = self.image(p);
            (u0, u1, v0, v1) = (u0.min(u), u1.max(u), v0.min(v), v1.max(v));
        }
        let (w, h) = (area.2 - area.0, area.3 - area.1);
        let span_u = (u1 - u0).max(1e-12);
        let span_v = (v1 - v0).max(1e-12);
        self.scale = (w / span_u).min(h / span_v);
        let (mid_u, mid_v) = (0.5 * (u0 + u1), 0.5 * (v0 + v1));
        self.centre = (
            0.5 * (area.0 + area.2) - self.scale * mid_u,
            0.5 * (area.1 + area.3) + self.scale * mid_v,
        );
    }
}

/// The fixed parts of every frame: geometry, polygon order, floor and camera.
struct Scene {
    base: [Vector3<f64>; 6],
    platform: [Vector3<f64>; 6],
    /// Anchor indices in the order of their angle about the centre (a closed polygon).
    base_order: [usize; 6],
    platform_order: [usize; 6],
    /// Height of the floor (the mean base-anchor height).
    floor_z: f64,
    /// Floor grid segments.
    grid: Vec<(Vector3<f64>, Vector3<f64>)>,
    camera: Camera,
    /// Render size, px.
    render: (u32, u32),
}

/// The six platform joints p + R·bᵢᴮ of the pose q.
fn platform_joints(platform: &[Vector3<f64>; 6], q: &[f64; 6]) -> [Vector3<f64>; 6] {
    let p = Vector3::new(q[0], q[1], q[2]);
    let r = rotation(&Vector3::new(q[3], q[4], q[5]));
    platform.map(|b| p + r * b)
}

/// Indices of the points sorted by their angle about their centroid in the xy plane.
fn angular_order(points: &[Vector3<f64>; 6]) -> [usize; 6] {
    let c = points.iter().sum::<Vector3<f64>>() / 6.0;
    let mut order = [0, 1, 2, 3, 4, 5];
    let angle = |i: usize| (points[i].y - c.y).atan2(points[i].x - c.x);
    order.sort_by(|&a, &b| angle(a).total_cmp(&angle(b)));
    order
}

impl Scene {
    fn new(geometry: &Geometry, frames: &[Sample], options: &AnimationOptions) -> Self {
        let base = *geometry.base_anchors();
        let platform = *geometry.platform_anchors();
        let floor_z = base.iter().map(|a| a.z).sum::<f64>() / 6.0;
        let radius = base
            .iter()
            .chain(platform.iter())
            .map(|a| a.xy().norm())
            .fold(0.0, f64::max)
            .max(1e-3);
        let grid = floor_grid(radius, floor_z);
        let mean_z = frames.iter().map(|s| s.q[2]).sum::<f64>() / frames.len() as f64;
        let target = Vector3::new(0.0, 0.0, 0.5 * (floor_z + mean_z));
        let extent = radius.max((mean_z - floor_z).abs());
        let mut camera = Camera::looking_at(target, CAMERA_DISTANCE * 1.5 * extent);
        let s = SUPERSAMPLE as f64;
        let (w, h) = (options.size.0 as f64 * s, options.size.1 as f64 * s);
        // Every point the animation will draw stays inside the scene box.
        let mut points: Vec<Vector3<f64>> = base.to_vec();
        points.extend(grid.iter().flat_map(|(a, b)| [*a, *b]));
        for sample in frames {
            points.extend(platform_joints(&platform, &sample.q));
            if let Some(r) = &sample.reference {
                points.extend(platform_joints(&platform, r));
            }
        }
        camera.fit(points.iter(), (0.03 * w, 0.15 * h, 0.80 * w, 0.96 * h));
        Self {
            base,
            platform,
            base_order: angular_order(&base),
            platform_order: angular_order(&platform),
            floor_z,
            grid,
            camera,
            render: (w as u32, h as u32),
        }
    }

    fn pixel(&self, p: &Vector3<f64>) -> (i32, i32) {
        let (x, y) = self.camera.pixel(p);
        (x.round() as i32, y.round() as i32)
    }

    fn polygon(&self, points: &[Vector3<f64>; 6], order: &[usize; 6]) -> Vec<(i32, i32)> {
        order.iter().map(|&i| self.pixel(&points[i])).collect()
    }
}

/// Floor grid lines around the base, spaced at a round fraction of the platform's size.
fn floor_grid(radius: f64, z: f64) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    let step = nice_step(radius / 4.0);
    let n = (1.4 * radius / step).ceil() as i32;
    let half = n as f64 * step;
    (-n..=n)
        .flat_map(|k| {
            let c = k as f64 * step;
            [
                (Vector3::new(c, -half, z), Vector3::new(c, half, z)),
                (Vector3::new(-half, c, z), Vector3::new(half, c, z)),
            ]
        })
        .collect()
}

/// The 1-2-5 step nearest above `x`.
fn nice_step(x: f64) -> f64 {
    let p = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * p)
        .find(|s| *s >= x * 0.999)
        .unwrap_or(10.0 * p)
}

// ---------------------------------------------------------------------------------------
// Colours

/// The force-scale level of `force` on ±`range`: −(L−1)/2 … (L−1)/2.
fn force_level(force: f64, range: f64) -> i32 {
    let half = ((FORCE_LEVELS - 1) / 2) as f64;
    ((force / range).clamp(-1.0, 1.0) * half).round() as i32
}

/// The colour of a force-scale level.
fn level_colour(level: i32) -> RGBColor {
    let half = ((FORCE_LEVELS - 1) / 2) as f64;
    let t = 0.5 * (1.0 + level as f64 / half);
    let f = t.clamp(0.0, 1.0) * (FORCE_ANCHORS.len() - 1) as f64;
    let k = (f.floor() as usize).min(FORCE_ANCHORS.len() - 2);
    let u = f - k as f64;
    let mix = |a: u8, b: u8| (a as f64 + u * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (FORCE_ANCHORS[k], FORCE_ANCHORS[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The colour a leg carrying `force` is drawn in.
fn force_colour(force: f64, range: f64) -> RGBColor {
    level_colour(force_level(force, range))
}

/// A fixed 256-colour palette: the force scale and the scene's colours exactly, a grey
/// ramp, and a colour cube for everything in between; nearest colours are looked up
/// through a table on 6 bits per channel, filled on first use.
struct Palette {
    rgb: Vec<u8>,
    lookup: Vec<u16>,
}

const UNSET: u16 = u16::MAX;

impl Palette {
    fn new() -> Self {
        let mut colours: Vec<(u8, u8, u8)> = Vec::with_capacity(256);
        let rgb = |c: RGBColor| (c.0, c.1, c.2);
        colours.push(rgb(style::BACKGROUND));
        for level in -((FORCE_LEVELS as i32 - 1) / 2)..=(FORCE_LEVELS as i32 - 1) / 2 {
            colours.push(rgb(level_colour(level)));
        }
        for c in [BASE_FILL, EDGE, GRID, PLATFORM, GHOST, style::TEXT] {
            colours.push(rgb(c));
        }
        for k in 0..32u32 {
            let g = (k * 255 / 31) as u8;
            colours.push((g, g, g));
        }
        let levels = |n: u32| (0..n).map(move |k| (k * 255 / (n - 1)) as u8);
        for r in levels(6) {
            for g in levels(6) {
                for b in levels(5) {
                    colours.push((r, g, b));
                }
            }
        }
        // Index 255 stays free for TRANSPARENT; padding repeats the background, which
        // the nearest-colour search never picks over its first occurrence.
        debug_assert!(colours.len() < 256);
        colours.resize(256, rgb(style::BACKGROUND));
        Self {
            rgb: colours.iter().flat_map(|&(r, g, b)| [r, g, b]).collect(),
            lookup: vec![UNSET; 1 << 18],
        }
    }

    /// The palette index nearest to (r, g, b).
    fn index(&mut self, r: u8, g: u8, b: u8) -> u8 {
        let key = ((r as usize >> 2) << 12) | ((g as usize >> 2) << 6) | (b as usize >> 2);
        if self.lookup[key] == UNSET {
            // The centre of the 4×4×4 cell of the key.
            let centre = |c: u8| ((c as i32 >> 2) << 2) * 2 + 3;
            let (cr, cg, cb) = (centre(r), centre(g), centre(b));
            let mut best = (i32::MAX, 0usize);
            for (i, p) in self.rgb.chunks_exact(3).enumerate() {
                let d = |a: i32, p: u8| a - 2 * p as i32;
                let (dr, dg, db) = (d(cr, p[0]), d(cg, p[1]), d(cb, p[2]));
                let dist = 2 * dr * dr + 4 * dg * dg + 3 * db * db;
                if dist < best.0 {
                    best = (dist, i);
                }
            }
            self.lookup[key] = best.1 as u16;
        }
        self.lookup[key] as u8
    }
}

// ---------------------------------------------------------------------------------------
// Drawing

fn text_style(size: u32, colour: &'static RGBColor) -> TextStyle<'static> {
    TextStyle::from((style::FONT, (size * SUPERSAMPLE) as f64).into_font()).color(colour)
}

/// Draws the segment a–b as a filled quad of `width` px (smooth edges after averaging).
fn draw_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    a: (f64, f64),
    b: (f64, f64),
    width: f64,
    colour: RGBColor,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len = (dx * dx + dy * dy).sqrt().max(1e-9);
    let (nx, ny) = (-dy / len * width * 0.5, dx / len * width * 0.5);
    let corner =
        |p: (f64, f64), s: f64| ((p.0 + s * nx).round() as i32, (p.1 + s * ny).round() as i32);
    area.draw(&Polygon::new(
        vec![
            corner(a, 1.0),
            corner(b, 1.0),
            corner(b, -1.0),
            corner(a, -1.0),
        ],
        colour.filled(),
    ))
}

/// Draws a polyline (closed: back to its first point) as dashes.
fn draw_dashed<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    points: &[(f64, f64)],
    closed: bool,
    dash: f64,
    width: f64,
    colour: RGBColor,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let edges = if closed {
        points.len()
    } else {
        points.len().saturating_sub(1)
    };
    for k in 0..edges {
        let (a, b) = (points[k], points[(k + 1) % points.len()]);
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let pieces = ((len / (2.0 * dash)).round() as usize).max(1);
        let period = len / pieces as f64;
        for j in 0..pieces {
            let s0 = j as f64 * period / len;
            let s1 = (j as f64 * period + 0.55 * period) / len;
            let at = |s: f64| (a.0 + s * (b.0 - a.0), a.1 + s * (b.1 - a.1));
            draw_bar(area, at(s0), at(s1), width, colour)?;
        }
    }
    Ok(())
}

/// Draws one frame into the render-size RGB buffer `buffer`; `stopped` is the label of the
/// last frame of a stopped run.
fn draw_frame(
    buffer: &mut [u8],
    scene: &Scene,
    sample: &Sample,
    options: &AnimationOptions,
    force_range: f64,
    stopped: Option<&str>,
    out: &Path,
) -> Result<(), FigureError> {
    let err = |e: DrawingAreaErrorKind<_>| FigureError::drawing(out, e);
    let root = BitMapBackend::with_buffer(buffer, scene.render).into_drawing_area();
    root.fill(&style::BACKGROUND).map_err(err)?;
    let joints = platform_joints(&scene.platform, &sample.q);
    draw_floor(&root, scene, &joints).map_err(err)?;
    draw_legs(&root, scene, &joints, &sample.tau, force_range).map_err(err)?;
    draw_platform(&root, scene, &joints, &sample.q).map_err(err)?;
    if let Some(r) = &sample.reference {
        draw_ghost(&root, scene, r).map_err(err)?;
    }
    draw_annotations(&root, scene, sample, options, force_range).map_err(err)?;
    if let Some(label) = stopped {
        draw_stop(&root, scene, label).map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// The floor grid, the base plate with its outline, and the platform's shadow on it.
fn draw_floor<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    scene: &Scene,
    joints: &[Vector3<f64>; 6],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let s = SUPERSAMPLE as f64;
    let cam = &scene.camera;
    for (a, b) in &scene.grid {
        draw_bar(root, cam.pixel(a), cam.pixel(b), 1.0 * s, GRID)?;
    }
    let base = scene.polygon(&scene.base, &scene.base_order);
    root.draw(&Polygon::new(base.clone(), BASE_FILL.filled()))?;
    // The platform's shadow straight down on the base plate.
    let shadow = joints.map(|p| Vector3::new(p.x, p.y, scene.floor_z));
    root.draw(&Polygon::new(
        scene.polygon(&shadow, &scene.platform_order),
        BLACK.mix(SHADOW_OPACITY).filled(),
    ))?;
    let mut outline = base.clone();
    outline.push(base[0]);
    root.draw(&PathElement::new(
        outline,
        EDGE.stroke_width(2 * SUPERSAMPLE),
    ))
}

/// The six legs, far to near, as outlined bars coloured by their force, with the base joints.
fn draw_legs<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    scene: &Scene,
    joints: &[Vector3<f64>; 6],
    tau: &[f64; 6],
    force_range: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let s = SUPERSAMPLE as f64;
    let cam = &scene.camera;
    let mut legs: Vec<usize> = (0..6).collect();
    let mid_depth = |i: usize| cam.depth(&(0.5 * (scene.base[i] + joints[i])));
    legs.sort_by(|&a, &b| mid_depth(b).total_cmp(&mid_depth(a)));
    for &i in &legs {
        let (a, b) = (cam.pixel(&scene.base[i]), cam.pixel(&joints[i]));
        draw_bar(root, a, b, 7.0 * s, EDGE)?;
        draw_bar(root, a, b, 5.0 * s, force_colour(tau[i], force_range))?;
        root.draw(&Circle::new(
            scene.pixel(&scene.base[i]),
            (4.0 * s) as i32,
            EDGE.filled(),
        ))?;
    }
    Ok(())
}

/// The platform: a light fill over the legs, its outline, its joints and its centre.
fn draw_platform<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    scene: &Scene,
    joints: &[Vector3<f64>; 6],
    q: &[f64; 6],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let s = SUPERSAMPLE as f64;
    let top = scene.polygon(joints, &scene.platform_order);
    root.draw(&Polygon::new(
        top.clone(),
        PLATFORM.mix(PLATFORM_FILL_OPACITY).filled(),
    ))?;
    let mut rim = top.clone();
    rim.push(top[0]);
    root.draw(&PathElement::new(
        rim,
        PLATFORM.stroke_width(2 * SUPERSAMPLE),
    ))?;
    for p in joints {
        root.draw(&Circle::new(
            scene.pixel(p),
            (3.5 * s) as i32,
            EDGE.filled(),
        ))?;
    }
    let centre = Vector3::new(q[0], q[1], q[2]);
    root.draw(&Circle::new(
        scene.pixel(&centre),
        (2.5 * s) as i32,
        PLATFORM.filled(),
    ))
}

/// The reference pose as a dashed outline with a cross at its centre.
fn draw_ghost<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    scene: &Scene,
    r: &[f64; 6],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let s = SUPERSAMPLE as f64;
    let cam = &scene.camera;
    let ghost = platform_joints(&scene.platform, r);
    let points: Vec<(f64, f64)> = scene
        .platform_order
        .iter()
        .map(|&i| cam.pixel(&ghost[i]))
        .collect();
    draw_dashed(root, &points, true, 6.0 * s, 1.6 * s, GHOST)?;
    let (cx, cy) = cam.pixel(&Vector3::new(r[0], r[1], r[2]));
    let arm = 5.0 * s;
    draw_bar(root, (cx - arm, cy), (cx + arm, cy), 1.6 * s, GHOST)?;
    draw_bar(root, (cx, cy - arm), (cx, cy + arm), 1.6 * s, GHOST)
}

/// Title, time stamp, legend of the ghost and the force colour bar.
fn draw_annotations<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    scene: &Scene,
    sample: &Sample,
    options: &AnimationOptions,
    force_range: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let s = SUPERSAMPLE as i32;
    let (w, h) = (scene.render.0 as i32, scene.render.1 as i32);
    let mut y = 14 * s;
    if let Some(title) = &options.title {
        root.draw(&Text::new(
            title.clone(),
            (16 * s, y),
            text_style(TITLE_SIZE, &style::TEXT),
        ))?;
        y += (TITLE_SIZE as i32 + 8) * s;
    }
    root.draw(&Text::new(
        format!("t = {:.3} s", sample.t),
        (16 * s, y),
        text_style(TIME_SIZE, &EDGE),
    ))?;
    if let Some(r) = &sample.reference {
        let position = (0..3)
            .map(|i| (sample.q[i] - r[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        let angle = (3..6)
            .map(|i| (sample.q[i] - r[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        root.draw(&Text::new(
            format!(
                "tracking error {:.1} mm, {:.1} mrad",
                1e3 * position,
                1e3 * angle
            ),
            (16 * s, y + (TIME_SIZE as i32 + 8) * s),
            text_style(LABEL_SIZE, &EDGE),
        ))?;
    }
    if options.reference {
        let ly = h - 22 * s;
        draw_dashed(
            root,
            &[(16.0 * s as f64, ly as f64), (52.0 * s as f64, ly as f64)],
            false,
            6.0 * s as f64,
            1.6 * s as f64,
            GHOST,
        )?;
        root.draw(&Text::new(
            "reference pose",
            (60 * s, ly),
            text_style(LABEL_SIZE, &style::TEXT).pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
    }

    // The colour bar: one band per force level, +range at the top.
    let (x0, x1) = (w * 86 / 100, w * 86 / 100 + 18 * s);
    let (y0, y1) = (h * 22 / 100, h * 82 / 100);
    let half = ((FORCE_LEVELS - 1) / 2) as i32;
    let band = (y1 - y0) as f64 / FORCE_LEVELS as f64;
    for (k, level) in (-half..=half).rev().enumerate() {
        let top = y0 + (k as f64 * band).round() as i32;
        let bottom = y0 + ((k + 1) as f64 * band).round() as i32;
        root.draw(&Rectangle::new(
            [(x0, top), (x1, bottom)],
            level_colour(level).filled(),
        ))?;
    }
    root.draw(&Rectangle::new(
        [(x0, y0), (x1, y1)],
        EDGE.stroke_width(SUPERSAMPLE),
    ))?;
    root.draw(&Text::new(
        "leg force (N)",
        ((x0 + x1) / 2, y0 - 14 * s),
        text_style(LABEL_SIZE, &style::TEXT).pos(Pos::new(HPos::Center, VPos::Bottom)),
    ))?;
    let digits = tick_digits(0.5 * force_range);
    for k in 0..=4 {
        let f = force_range * (1.0 - 0.5 * k as f64);
        let ty = y0 + ((y1 - y0) as f64 * k as f64 / 4.0).round() as i32;
        root.draw(&PathElement::new(
            vec![(x1, ty), (x1 + 5 * s, ty)],
            EDGE.stroke_width(SUPERSAMPLE),
        ))?;
        root.draw(&Text::new(
            format_force(f, digits),
            (x1 + 8 * s, ty),
            text_style(LABEL_SIZE, &style::TEXT).pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
    }
    Ok(())
}

/// The mark of a stopped run's last frame: a red frame round the image and the label in red
/// at the bottom right, on a white ground.
fn draw_stop<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    scene: &Scene,
    label: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let s = SUPERSAMPLE as i32;
    let (w, h) = (scene.render.0 as i32, scene.render.1 as i32);
    let border = 4 * s;
    for rect in [
        [(0, 0), (w, border)],
        [(0, h - border), (w, h)],
        [(0, 0), (border, h)],
        [(w - border, 0), (w, h)],
    ] {
        root.draw(&Rectangle::new(rect, STOP.filled()))?;
    }
    let style = TextStyle::from((style::FONT, (TIME_SIZE * SUPERSAMPLE) as f64).into_font())
        .color(&STOP)
        .pos(Pos::new(HPos::Right, VPos::Bottom));
    let (tw, th) = root.estimate_text_size(label, &style)?;
    let (x, y) = (w - 14 * s, h - 12 * s);
    root.draw(&Rectangle::new(
        [
            (x - tw as i32 - 6 * s, y - th as i32 - 4 * s),
            (x + 4 * s, y + 4 * s),
        ],
        style::BACKGROUND.filled(),
    ))?;
    root.draw(&Text::new(label.to_string(), (x, y), style))
}

/// Decimals that show the tick step `step` exactly (at most 3).
fn tick_digits(step: f64) -> usize {
    (0..3)
        .find(|&d| {
            let scaled = step * 10f64.powi(d as i32);
            (scaled - scaled.round()).abs() < 1e-6 * scaled.abs().max(1.0)
        })
        .unwrap_or(3)
}

/// A tick label of the force scale with `digits` decimals, a sign and a true minus.
fn format_force(f: f64, digits: usize) -> String {
    let text = format!("{:.digits$}", f.abs());
    let zero = !text.bytes().any(|b| (b'1'..=b'9').contains(&b));
    match (zero, f < 0.0) {
        (true, _) => format!("{:.digits$}", 0.0),
        (false, true) => format!("\u{2212}{text}"),
        (false, false) => format!("+{text}"),
    }
}

/// The round force at or above `x` that the colour scale spans: 1, 1.2, 1.5, 2, 2.5, 3,
/// 4, 5, 6 or 8 times a power of ten.
fn nice_range(x: f64) -> f64 {
    let p = 10f64.powf(x.log10().floor());
    [1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0]
        .iter()
        .map(|m| m * p)
        .find(|r| *r >= x * (1.0 - 1e-9))
        .unwrap_or(10.0 * p)
}

/// Averages the render-size buffer down to the output size and maps it to palette indices.
fn reduce(render: &[u8], scene: &Scene, palette: &mut Palette, indices: &mut [u8]) {
    let s = SUPERSAMPLE as usize;
    let rw = scene.render.0 as usize;
    let ow = rw / s;
    let n = (s * s) as u32;
    for (k, index) in indices.iter_mut().enumerate() {
        let (ox, oy) = (k % ow, k / ow);
        let mut sum = [0u32; 3];
        for dy in 0..s {
            let row = (oy * s + dy) * rw;
            for dx in 0..s {
                let p = 3 * (row + ox * s + dx);
                for c in 0..3 {
                    sum[c] += render[p + c] as u32;
                }
            }
        }
        let avg = sum.map(|v| ((v + n / 2) / n) as u8);
        *index = palette.index(avg[0], avg[1], avg[2]);
    }
}

/// The palette index never chosen for a colour; it marks pixels kept from the frame before.
const TRANSPARENT: u8 = 255;

/// The GIF frame that turns the image `previous` into `current` (both `width` px wide):
/// the bounding box of the changed pixels, with unchanged ones transparent (a 1-px
/// transparent frame if nothing changed). `patch` is reused for the pixels.
fn delta_frame<'a>(
    previous: &[u8],
    current: &[u8],
    width: usize,
    patch: &'a mut Vec<u8>,
    delay: u16,
) -> gif::Frame<'a> {
    let height = current.len() / width;
    let (mut x0, mut y0, mut x1, mut y1) = (width, height, 0, 0);
    for (k, (a, b)) in previous.iter().zip(current).enumerate() {
        if a != b {
            let (x, y) = (k % width, k / width);
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1));
        }
    }
    patch.clear();
    if x0 >= x1 {
        (x0, y0, x1, y1) = (0, 0, 1, 1);
        patch.push(TRANSPARENT);
    } else {
        for y in y0..y1 {
            let row = y * width;
            patch.extend(
                previous[row + x0..row + x1]
                    .iter()
                    .zip(&current[row + x0..row + x1])
                    .map(|(a, b)| if a == b { TRANSPARENT } else { *b }),
            );
        }
    }
    gif::Frame {
        left: x0 as u16,
        top: y0 as u16,
        width: (x1 - x0) as u16,
        height: (y1 - y0) as u16,
        delay,
        transparent: Some(TRANSPARENT),
        dispose: gif::DisposalMethod::Keep,
        buffer: Cow::Borrowed(patch.as_slice()),
        ..gif::Frame::default()
    }
}

/// Draws every frame and writes the GIF.
fn encode(
    scene: &Scene,
    frames: &[Sample],
    options: &AnimationOptions,
    force_range: f64,
    ending: Ending<'_>,
    out: &Path,
) -> Result<(), FigureError> {
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| FigureError::io(dir, e))?;
    }
    let file = File::create(out).map_err(|e| FigureError::io(out, e))?;
    let gif_error = |e: gif::EncodingError| match e {
        gif::EncodingError::Io(error) => FigureError::io(out, error),
        other => FigureError::drawing(out, other),
    };
    let mut palette = Palette::new();
    let (w, h) = options.size;
    let mut encoder = gif::Encoder::new(BufWriter::new(file), w as u16, h as u16, &palette.rgb)
        .map_err(gif_error)?;
    encoder
        .set_repeat(gif::Repeat::Infinite)
        .map_err(gif_error)?;
    let mut render = vec![0u8; 3 * scene.render.0 as usize * scene.render.1 as usize];
    let mut indices = vec![0u8; w as usize * h as usize];
    let mut previous = vec![TRANSPARENT; indices.len()];
    let mut patch = Vec::with_capacity(indices.len());
    for (k, sample) in frames.iter().enumerate() {
        let last = k + 1 == frames.len();
        let stopped = ending.stopped.filter(|_| last);
        draw_frame(
            &mut render,
            scene,
            sample,
            options,
            force_range,
            stopped,
            out,
        )?;
        reduce(&render, scene, &mut palette, &mut indices);
        let delay = match stopped {
            Some(_) => ending.delay.max(STOP_HOLD),
            None => ending.delay,
        };
        let frame = delta_frame(&previous, &indices, w as usize, &mut patch, delay);
        encoder.write_frame(&frame).map_err(gif_error)?;
        std::mem::swap(&mut previous, &mut indices);
    }
    let writer = encoder.into_inner().map_err(gif_error)?;
    writer
        .into_inner()
        .map_err(|e| FigureError::io(out, e.into_error()))?
        .sync_all()
        .map_err(|e| FigureError::io(out, e))?;
    Ok(())
}

/// The path of a log's default run config: `config.toml` in the log's folder.
pub fn default_config(log: &Path) -> PathBuf {
    log.parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .join(CONFIG)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn force_scale_is_symmetric_and_saturates() {
        assert_eq!(force_colour(0.0, 50.0), RGBColor(214, 214, 214));
        assert_eq!(force_colour(50.0, 50.0), RGBColor(178, 18, 38));
        assert_eq!(force_colour(-50.0, 50.0), RGBColor(44, 72, 180));
        assert_eq!(force_colour(500.0, 50.0), force_colour(50.0, 50.0));
        // Half the range is the second anchor: level 5 of ±10.
        assert_eq!(force_level(-25.0, 50.0), -5);
        assert_eq!(force_colour(-25.0, 50.0), RGBColor(128, 168, 240));
        assert_eq!(force_level(2.4, 50.0), 0);
        assert_eq!(force_level(2.6, 50.0), 1);
    }

    #[test]
    fn palette_keeps_its_exact_colours() {
        let mut palette = Palette::new();
        assert_eq!(palette.rgb.len(), 768);
        let mut hit = |c: RGBColor| {
            let i = palette.index(c.0, c.1, c.2) as usize;
            (
                palette.rgb[3 * i],
                palette.rgb[3 * i + 1],
                palette.rgb[3 * i + 2],
            )
        };
        for level in -10..=10 {
            let c = level_colour(level);
            let got = hit(c);
            let err = |a: u8, b: u8| (a as i32 - b as i32).abs();
            assert!(
                err(got.0, c.0) <= 4 && err(got.1, c.1) <= 4 && err(got.2, c.2) <= 4,
                "level {level}: {c:?} -> {got:?}"
            );
        }
        assert_eq!(hit(style::BACKGROUND), (255, 255, 255));
        assert_eq!(hit(RGBColor(0, 0, 0)), (0, 0, 0));
        for v in (0..=255).step_by(17) {
            for (r, g, b) in [(v, 255 - v, v / 2), (v, v, v), (255, v, 0)] {
                assert_ne!(palette.index(r, g, b), TRANSPARENT);
            }
        }
    }

    #[test]
    fn camera_centres_the_target_and_keeps_up_up() {
        let target = Vector3::new(0.0, 0.0, 0.1);
        let mut cam = Camera::looking_at(target, 1.0);
        assert!((cam.forward.norm() - 1.0).abs() < 1e-12);
        assert!(cam.right.dot(&cam.forward).abs() < 1e-12);
        assert!(cam.up.z > 0.0 && cam.right.z.abs() < 1e-12);
        let (u, v) = cam.image(&target);
        assert!(u.abs() < 1e-12 && v.abs() < 1e-12);
        // A point above the target is drawn above it (smaller pixel y).
        let pts = [Vector3::new(-0.2, -0.2, 0.0), Vector3::new(0.2, 0.2, 0.3)];
        cam.fit(pts.iter(), (0.0, 0.0, 100.0, 100.0));
        let below = cam.pixel(&target);
        let above = cam.pixel(&(target + Vector3::new(0.0, 0.0, 0.05)));
        assert!(above.1 < below.1);
        for p in &pts {
            let (x, y) = cam.pixel(p);
            assert!((-1e-9..=100.0 + 1e-9).contains(&x) && (-1e-9..=100.0 + 1e-9).contains(&y));
        }
    }

    #[test]
    fn real_time_step_and_labels() {
        assert_eq!(real_time_every(25.0, 1e-3), 40);
        assert_eq!(real_time_every(30.0, 1e-3), 33);
        assert_eq!(real_time_every(25.0, 0.1), 1);
        assert_eq!(format_force(100.0, 0), "+100");
        assert_eq!(format_force(-50.0, 0), "\u{2212}50");
        assert_eq!(format_force(0.0, 1), "0.0");
        assert_eq!(format_force(-0.001, 2), "0.00");
        assert_eq!(tick_digits(50.0), 0);
        assert_eq!(tick_digits(0.6), 1);
        assert_eq!(tick_digits(1.25), 2);
        assert_eq!(nice_range(10.07), 12.0);
        assert_eq!(nice_range(100.0), 100.0);
        assert_eq!(nice_range(0.031), 0.04);
        assert_eq!(nice_step(0.05), 0.05);
        assert_eq!(nice_step(0.06), 0.1);
    }

    #[test]
    fn delta_frames_rebuild_the_image() {
        let width = 7;
        let previous: Vec<u8> = (0..42).map(|k| (k % 5) as u8).collect();
        let mut current = previous.clone();
        current[7 * 2 + 3] = 9;
        current[7 * 4 + 1] = 8;
        let mut patch = Vec::new();
        let frame = delta_frame(&previous, &current, width, &mut patch, 4);
        assert_eq!(
            (frame.left, frame.top, frame.width, frame.height),
            (1, 2, 3, 3)
        );
        let mut rebuilt = previous.clone();
        for (k, &p) in frame.buffer.iter().enumerate() {
            let (x, y) = (frame.left as usize + k % 3, frame.top as usize + k / 3);
            if p != TRANSPARENT {
                rebuilt[y * width + x] = p;
            }
        }
        assert_eq!(rebuilt, current);
        assert_eq!(
            frame.buffer.iter().filter(|&&p| p != TRANSPARENT).count(),
            2
        );
        let still = delta_frame(&current, &current, width, &mut patch, 4);
        assert_eq!((still.width, still.height), (1, 1));
        assert_eq!(still.buffer[0], TRANSPARENT);
    }

    #[test]
    fn polygon_order_goes_round() {
        let g = Geometry::paper();
        for points in [g.base_anchors(), g.platform_anchors()] {
            let order = angular_order(points);
            let mut sorted = order;
            sorted.sort();
            assert_eq!(sorted, [0, 1, 2, 3, 4, 5]);
            // Every turn of the closed polygon is to the left: convex, counter-clockwise.
            for k in 0..6 {
                let (a, b, c) = (
                    points[order[k]],
                    points[order[(k + 1) % 6]],
                    points[order[(k + 2) % 6]],
                );
                let turn = (b - a).xy().perp(&(c - b).xy());
                assert!(turn > 0.0, "turn {k}: {turn}");
            }
        }
    }

    #[test]
    fn platform_joints_follow_the_pose() {
        let b = Vector3::new(0.1, 0.0, 0.0);
        let anchors = [b; 6];
        let level = platform_joints(&anchors, &[0.01, 0.02, 0.25, 0.0, 0.0, 0.0]);
        assert!((level[0] - Vector3::new(0.11, 0.02, 0.25)).norm() < 1e-15);
        // ψ = 90° turns the platform's x axis into frame A's y axis.
        let yawed = platform_joints(&anchors, &[0.0, 0.0, 0.25, 0.0, 0.0, FRAC_PI_2]);
        assert!((yawed[3] - Vector3::new(0.0, 0.1, 0.25)).norm() < 1e-15);
        // θ = 90° about y: x goes to −z.
        let pitched = platform_joints(&anchors, &[0.0, 0.0, 0.25, 0.0, FRAC_PI_2, 0.0]);
        assert!((pitched[5] - Vector3::new(0.0, 0.0, 0.15)).norm() < 1e-15);
    }
}
