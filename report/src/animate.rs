//! An animated GIF of a run (`nhwmm animate RUN.csv`, and beside the CSVs of every
//! `nhwmm run`): the robot seen from above -- base footprint, both wheels, the axle,
//! the arm's two links -- with the end-effector and look-ahead points, their desired
//! paths (dashed) and their traces so far, the time and the current errors.
//!
//! The geometry is the robot's own: [`Params`] (defaults, with the run's start values
//! of `b`, `r`, `d`, `L_a`, `L_1`, `L_2` from the CSV's header, or the plant FMU's
//! for `nhwmm simulate-plant`) and the body points of [`Kinematics`]; a CSV whose
//! points disagree with them is refused. The view is fixed for the whole run, equal scales on both axes.
//! Frames are drawn with plotters, mapped to a fixed palette and stored as the
//! rectangle that changed since the previous frame (unchanged pixels transparent), so
//! a 20 s run stays far below 1 MB.

use crate::plot::{bounds, equal_aspect, err, fitting_size, register_fonts, thin, P};
use nhwmm_robot::kinematics::q;
use nhwmm_robot::{Coords, Kinematics, Params, Speeds};
use nhwmm_studies::coupling::Plant;
use nhwmm_studies::error::{bail, Error, Result};
use nhwmm_studies::metrics::index_at;
use nhwmm_studies::table::Table;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::HashMap;
use std::path::Path;

/// Drawing constants (the paper's Table I has no chassis outline or wheel width):
/// the footprint is a rectangle centred on the CM, this long, and as wide as the
/// track leaves inside the wheels; wheels are `2 r` long and this wide.
pub const BODY_LENGTH: f64 = 0.40;
/// The wheels' drawn width [m] (see [`BODY_LENGTH`]).
pub const WHEEL_WIDTH: f64 = 0.035;
/// Clearance between the footprint and a wheel [m].
const WHEEL_GAP: f64 = 0.01;

/// Playback frame rate [1/s]; GIF delays are whole centiseconds, so 100 / fps must be.
pub const FPS: u32 = 20;
/// Runs longer than this [s] play sped up by a whole factor, to about this long.
pub const MAX_PLAYBACK: f64 = 10.0;
/// Canvas width [px]; the height follows the paths' aspect ratio.
pub const WIDTH: u32 = 640;
const HEADER: u32 = 52;

/// The fill of the base footprint: no other element has this colour (the tests find
/// the base by it).
pub const BODY: RGBColor = RGBColor(140, 200, 160);
const RED: RGBColor = RGBColor(214, 39, 40);
const BLUE: RGBColor = RGBColor(31, 119, 180);
const RED_LIGHT: RGBColor = RGBColor(240, 160, 160);
const BLUE_LIGHT: RGBColor = RGBColor(150, 190, 225);
const ARM: RGBColor = RGBColor(230, 130, 30);
const DARK: RGBColor = RGBColor(40, 40, 40);

/// The colours a frame is reduced to (GIF palettes have at most 256; a few keep the
/// frames small). Text antialiasing lands on the greys.
const PALETTE: [RGBColor; 14] = [
    WHITE,
    BLACK,
    DARK,
    RGBColor(90, 90, 90),
    RGBColor(140, 140, 140),
    RGBColor(190, 190, 190),
    RGBColor(225, 225, 225),
    BODY,
    RED,
    BLUE,
    RED_LIGHT,
    BLUE_LIGHT,
    ARM,
    RGBColor(245, 245, 245),
];
const TRANSPARENT_INDEX: u8 = PALETTE.len() as u8;

/// How to render.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// frames per second of playback
    pub fps: u32,
    /// sim seconds per second of playback; `None`: 1, or the whole factor that plays
    /// the run in about [`MAX_PLAYBACK`]
    pub speed: Option<u32>,
    /// the canvas width [px]
    pub width: u32,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            fps: FPS,
            speed: None,
            width: WIDTH,
        }
    }
}

impl Options {
    /// The playback speed for a run of `duration` sim seconds.
    pub fn speed_for(&self, duration: f64) -> u32 {
        self.speed
            .unwrap_or_else(|| (duration / MAX_PLAYBACK - 1e-9).ceil().max(1.0) as u32)
    }

    /// The sim times of the frames over `[0, duration]`: every `speed / fps`, and the
    /// end.
    pub fn frame_times(&self, duration: f64) -> Vec<f64> {
        let dt = self.speed_for(duration) as f64 / self.fps as f64;
        let n = (duration / dt - 1e-9).ceil().max(0.0) as usize;
        (0..=n).map(|k| (k as f64 * dt).min(duration)).collect()
    }

    fn check(&self) -> Result<()> {
        if self.fps == 0 || 100 % self.fps != 0 {
            bail!(
                "a frame rate of {} per second is not a whole number of centiseconds per frame (GIF delays are): use 10, 20, 25 or 50",
                self.fps
            );
        }
        if self.speed == Some(0) {
            bail!("a speed-up of 0 plays nothing");
        }
        if !(160..=4000).contains(&self.width) {
            bail!("a width of {} px is outside 160 to 4000", self.width);
        }
        Ok(())
    }
}

/// What a run's CSV says about the robot, row by row.
pub struct Track {
    /// the times [s]
    pub t: Vec<f64>,
    /// `q` with the wheel angles left at 0 (they do not show from above)
    pub pose: Vec<Coords>,
    /// the end-effector's positions
    pub ee: Vec<P>,
    /// the look-ahead point's positions
    pub la: Vec<P>,
    /// empty for the plant alone (`nhwmm simulate-plant`): no desired paths
    pub ee_d: Vec<P>,
    /// the look-ahead point's desired positions (empty likewise)
    pub la_d: Vec<P>,
    /// `"actual"` (the plant's) or `"estimated"` (the controller's, without a plant)
    pub source: &'static str,
    /// the robot's parameters (its lengths)
    pub params: Params,
}

fn pairs(t: &Table, x: &str, y: &str) -> Result<Vec<P>> {
    Ok(t.column(x)?.into_iter().zip(t.column(y)?).collect())
}

/// `name=value` start values of `fmu` in the CSV header that `nhwmm run` writes.
fn start_values<'a>(comments: &'a [String], fmu: &str) -> Vec<(&'a str, &'a str)> {
    comments
        .iter()
        .filter_map(|c| c.strip_prefix(fmu)?.strip_prefix(": "))
        .filter_map(|c| c.split_once("start values: ").map(|(_, v)| v))
        .flat_map(|v| v.split(", ").filter_map(|kv| kv.split_once('=')))
        .collect()
}

/// Default parameters with the run's start values of the drawn lengths.
fn geometry(comments: &[String], fmu: &str) -> Result<Params> {
    let mut p = Params::default();
    for (name, text) in start_values(comments, fmu) {
        let field = match name {
            "b" => &mut p.b,
            "r" => &mut p.r,
            "d" => &mut p.d,
            "L_a" => &mut p.l_a,
            "L_1" => &mut p.l_1,
            "L_2" => &mut p.l_2,
            _ => continue,
        };
        *field = text.parse().map_err(|source| Error::Number {
            what: format!("start value {name}={text} of {fmu} is not a number"),
            source,
        })?;
    }
    Ok(p)
}

/// The plant FMU whose columns a co-simulation's recording has.
fn plant_of(t: &Table) -> Option<Plant> {
    Plant::of_columns(|c| t.col(c).is_ok())
}

/// The controller's desired point `x_<point>_d`, if the run had a controller.
fn desired(t: &Table, point: &str) -> Result<Vec<P>> {
    let (x, y) = (
        format!("NhwmmController.x_{point}_d"),
        format!("NhwmmController.y_{point}_d"),
    );
    if t.col(&x).is_err() && plant_of(t).is_none() && t.col("x_c").is_ok() {
        return Ok(vec![]);
    }
    pairs(t, &x, &y)
}

impl Track {
    /// From the columns `nhwmm run` writes: the plant's state, or (link mode, no
    /// plant) the controller's estimates.
    pub fn from_table(t: &Table, comments: &[String]) -> Result<Self> {
        let fmu = match plant_of(t) {
            None if t.col("NhwmmController.x_c_est").is_ok() => "NhwmmController",
            p => p.unwrap_or_default().id(),
        };
        Self::with_params(t, geometry(comments, fmu)?)
    }

    /// As [`Track::from_table`], with the robot's parameters given.
    pub fn with_params(t: &Table, params: Params) -> Result<Self> {
        // a co-simulation names the plant's columns NhwmmPlant.* (or
        // NhwmmContactPlant.*); the plant alone (`nhwmm simulate-plant`) by the bare names
        let prefix = if let Some(p) = plant_of(t) {
            Some(format!("{}.", p.id()))
        } else if t.col("x_c").is_ok() {
            Some(String::new())
        } else {
            None
        };
        let plant = prefix.is_some();
        let c = |n: &str| format!("NhwmmController.{n}");
        let p = |n: &str| format!("{}{n}", prefix.as_deref().unwrap_or_default());
        let time = t.column("time")?;
        let (xc, yc, phi, th1, th2, ee, la) = if plant {
            (
                t.column(&p("x_c"))?,
                t.column(&p("y_c"))?,
                t.column(&p("phi"))?,
                t.column(&p("theta_1"))?,
                t.column(&p("theta_2"))?,
                pairs(t, &p("x_e"), &p("y_e"))?,
                pairs(t, &p("x_a"), &p("y_a"))?,
            )
        } else {
            let phi = t.column(&c("phi_est"))?;
            let th1: Vec<f64> = phi
                .iter()
                .zip(t.column(&c("q_1"))?)
                .map(|(a, b)| a + b)
                .collect();
            let th2 = th1
                .iter()
                .zip(t.column(&c("q_2"))?)
                .map(|(a, b)| a + b)
                .collect();
            (
                t.column(&c("x_c_est"))?,
                t.column(&c("y_c_est"))?,
                phi,
                th1,
                th2,
                pairs(t, &c("x_e_est"), &c("y_e_est"))?,
                pairs(t, &c("x_a_est"), &c("y_a_est"))?,
            )
        };
        if time.is_empty() {
            bail!("the run has no rows");
        }
        let pose = (0..time.len())
            .map(|k| {
                let mut q = Coords::zeros();
                q[q::X_C] = xc[k];
                q[q::Y_C] = yc[k];
                q[q::PHI] = phi[k];
                q[q::THETA_1] = th1[k];
                q[q::THETA_2] = th2[k];
                q
            })
            .collect();
        let track = Self {
            t: time,
            pose,
            ee,
            la,
            ee_d: desired(t, "e")?,
            la_d: desired(t, "a")?,
            source: if plant { "actual" } else { "estimated" },
            params,
        };
        track.check_geometry()?;
        Ok(track)
    }

    /// The drawn arm must end where the CSV's end-effector is: otherwise the run used
    /// lengths the header does not tell.
    fn check_geometry(&self) -> Result<()> {
        let k = self.kinematics(0);
        let (e, a) = (k.end_effector.pos, k.look_ahead.pos);
        let off = (e.x - self.ee[0].0)
            .hypot(e.y - self.ee[0].1)
            .max((a.x - self.la[0].0).hypot(a.y - self.la[0].1));
        // NaN counts as off
        if off.is_nan() || off >= 1e-6 {
            bail!(
                "at t = {} the drawn robot (b = {}, d = {}, L_a = {}, L_1 = {}, L_2 = {}) puts the end-effector or the look-ahead point {off:.3e} m from the CSV's: the run used other lengths than its header says",
                self.t[0], self.params.b, self.params.d, self.params.l_a, self.params.l_1, self.params.l_2
            );
        }
        Ok(())
    }

    /// The robot's kinematics at `row` (at rest: positions only).
    pub fn kinematics(&self, row: usize) -> Kinematics {
        Kinematics::new(&self.params, &self.pose[row], &Speeds::zeros())
    }

    /// The run's length [s].
    pub fn duration(&self) -> f64 {
        self.t[self.t.len() - 1] - self.t[0]
    }
}

/// The outline of the robot at one row, in world coordinates.
pub struct Drawing {
    /// the footprint's corners
    pub body: [P; 4],
    /// each wheel's corners
    pub wheels: [[P; 4]; 2],
    /// the axle's ends
    pub axle: [P; 2],
    /// look-ahead point (joint 1), elbow, end-effector
    pub arm: [P; 3],
}

fn xy<V: std::ops::Index<usize, Output = f64>>(v: V) -> P {
    (v[0], v[1])
}

/// A rectangle of half sizes `a` (along `e`) and `c` (along `n`) about `m`.
fn rect(m: P, e: P, n: P, a: f64, c: f64) -> [P; 4] {
    let at = |s: f64, t: f64| (m.0 + s * e.0 + t * n.0, m.1 + s * e.1 + t * n.1);
    [at(a, c), at(a, -c), at(-a, -c), at(-a, c)]
}

/// The robot's outline at `row` of `track`.
pub fn drawing(track: &Track, row: usize) -> Drawing {
    outline(&track.params, &track.pose[row])
}

/// The robot with parameters `p` at configuration `q`, from its kinematics.
pub fn outline(p: &Params, q: &Coords) -> Drawing {
    let k = Kinematics::new(p, q, &Speeds::zeros());
    let (e, n) = (xy(k.base.e), xy(k.base.n));
    let half_width = (p.b - WHEEL_WIDTH / 2.0 - WHEEL_GAP).max(0.01);
    let hubs = [xy(k.hub_right.pos), xy(k.hub_left.pos)];
    Drawing {
        body: rect(xy(k.cm.pos), e, n, BODY_LENGTH / 2.0, half_width),
        wheels: hubs.map(|h| rect(h, e, n, p.r, WHEEL_WIDTH / 2.0)),
        axle: hubs,
        arm: [
            xy(k.look_ahead.pos),
            xy(k.elbow.pos),
            xy(k.end_effector.pos),
        ],
    }
}

/// The fixed frame layout: canvas size and the world-to-pixel map of the plan view.
pub struct Layout {
    /// the canvas width [px]
    pub width: u32,
    /// the canvas height [px]
    pub height: u32,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
}

const MARGIN: u32 = 8;
const X_LABELS: u32 = 36;
const Y_LABELS: u32 = 54;

impl Layout {
    /// A layout `width` px wide that holds the whole run of `track`.
    pub fn new(track: &Track, width: u32) -> Self {
        let rows = (0..track.t.len()).step_by((track.t.len() / 400).max(1));
        let robot: Vec<P> = rows
            .flat_map(|k| {
                let d = drawing(track, k);
                let mut v = d.body.to_vec();
                v.extend(d.wheels.iter().flatten());
                v.extend(d.arm);
                v
            })
            .collect();
        let b = bounds(
            robot
                .into_iter()
                .chain(track.ee_d.iter().copied())
                .chain(track.la_d.iter().copied())
                .chain(track.ee.iter().copied())
                .chain(track.la.iter().copied()),
        );
        let pw = (width - 2 * MARGIN - Y_LABELS) as f64;
        let aspect = (b.3 - b.2) / (b.1 - b.0).max(1e-6);
        let ph = (pw * aspect * 1.12).clamp(0.3 * pw, 1.1 * pw);
        let (x, y) = equal_aspect(b, pw, ph);
        let height = HEADER + ph.round() as u32 + 2 * MARGIN + X_LABELS;
        Self {
            width,
            height,
            x,
            y,
        }
    }

    /// The plan view's pixel map, as plotters applies it.
    pub fn coord(&self) -> Cartesian2d<RangedCoordf64, RangedCoordf64> {
        let (l, t) = ((MARGIN + Y_LABELS) as i32, (HEADER + MARGIN) as i32);
        let (r, b) = (
            (self.width - MARGIN) as i32,
            (self.height - MARGIN - X_LABELS) as i32,
        );
        // as ChartBuilder lays it out: last pixel inclusive, y upwards
        Cartesian2d::new(self.x.clone(), self.y.clone(), (l..r - 1, b - 1..t))
    }

    /// Pixel of a world point.
    pub fn pixel(&self, p: P) -> (i32, i32) {
        self.coord().translate(&p)
    }
}

/// Draws the frame at `row` (the traces up to it) into `rgb`.
fn draw_frame(
    track: &Track,
    layout: &Layout,
    row: usize,
    title: &str,
    speed: u32,
    rgb: &mut [u8],
) -> Result<()> {
    let (w, h) = (layout.width, layout.height);
    let root = BitMapBackend::with_buffer(rgb, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;

    // header: what ran, then the time and the errors
    let size = fitting_size(title, 16, w - 2 * MARGIN);
    root.draw_text(
        title,
        &("sans-serif", size)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top)),
        (w as i32 / 2, 4),
    )
    .map_err(err)?;
    let dist = |a: P, b: P| (a.0 - b.0).hypot(a.1 - b.1);
    let pace = if speed == 1 {
        "real time".to_owned()
    } else {
        format!("{speed}x real time")
    };
    let mut parts = vec![(format!("t = {:5.2} s ({pace})", track.t[row]), BLACK)];
    if let (Some(e), Some(a)) = (track.ee_d.get(row), track.la_d.get(row)) {
        parts.push((
            format!("end-effector error {:.1e} m", dist(track.ee[row], *e)),
            RED,
        ));
        parts.push((
            format!("look-ahead error {:.1e} m", dist(track.la[row], *a)),
            BLUE,
        ));
    }
    let line: String = parts
        .iter()
        .map(|p| p.0.as_str())
        .collect::<Vec<_>>()
        .join("    ");
    let size = fitting_size(&line, 15, w - 2 * MARGIN);
    let font = ("sans-serif", size).into_font();
    let gap = font.box_size("    ").map_err(err)?.0 as i32;
    let widths: Vec<i32> = parts
        .iter()
        .map(|p| font.box_size(&p.0).map(|s| s.0 as i32).map_err(err))
        .collect::<Result<_>>()?;
    let total = widths.iter().sum::<i32>() + gap * (parts.len() as i32 - 1);
    let mut x = (w as i32 - total) / 2;
    for ((text, color), width) in parts.iter().zip(&widths) {
        root.draw_text(text, &font.color(color), (x, 28))
            .map_err(err)?;
        x += width + gap;
    }

    // the plan view: axes, desired paths, traces, robot
    let (_, lower) = root.split_vertically(HEADER);
    let mut chart = ChartBuilder::on(&lower)
        .margin(MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(layout.x.clone(), layout.y.clone())
        .map_err(err)?;
    let corners = [
        (layout.x.start, layout.y.start),
        (layout.x.end, layout.y.end),
    ];
    let (mine, plotters) = (
        corners.map(|p| layout.pixel(p)),
        corners.map(|p| chart.as_coord_spec().translate(&p)),
    );
    if mine != plotters {
        bail!("the layout maps the view to {mine:?}, plotters to {plotters:?}");
    }
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 12))
        // + 0.0: no "-0.0"
        .x_label_formatter(&|v| format!("{:.1}", v + 0.0))
        .y_label_formatter(&|v| format!("{:.1}", v + 0.0))
        .bold_line_style(RGBColor(225, 225, 225))
        .light_line_style(RGBColor(245, 245, 245))
        .x_labels(8)
        .y_labels(6)
        .draw()
        .map_err(err)?;
    for (path, color) in [(&track.ee_d, RED_LIGHT), (&track.la_d, BLUE_LIGHT)] {
        let (x, y): (Vec<f64>, Vec<f64>) = path.iter().copied().unzip();
        chart
            .draw_series(DashedLineSeries::new(
                thin(&x, &y, 600),
                6,
                5,
                color.stroke_width(1),
            ))
            .map_err(err)?;
    }
    // the traces through the same rows in every frame (and the current one), so what
    // was drawn stays put and the frame deltas stay small
    let stride = (track.t.len() / 1000).max(1);
    for (path, color) in [(&track.ee, RED), (&track.la, BLUE)] {
        let points = (0..row).step_by(stride).chain([row]).map(|k| path[k]);
        chart
            .draw_series(LineSeries::new(points, color.stroke_width(2)))
            .map_err(err)?;
    }
    let d = drawing(track, row);
    chart
        .draw_series([
            Polygon::new(d.body.to_vec(), BODY.filled()),
            Polygon::new(d.wheels[0].to_vec(), DARK.filled()),
            Polygon::new(d.wheels[1].to_vec(), DARK.filled()),
        ])
        .map_err(err)?;
    let mut outline = d.body.to_vec();
    outline.push(d.body[0]);
    chart
        .draw_series([
            PathElement::new(outline, DARK.stroke_width(1)),
            PathElement::new(d.axle.to_vec(), DARK.stroke_width(2)),
            PathElement::new(d.arm.to_vec(), ARM.stroke_width(5)),
        ])
        .map_err(err)?;
    let rings = [(&track.la_d, BLUE), (&track.ee_d, RED)]
        .into_iter()
        .filter_map(|(path, color)| Some(Circle::new(*path.get(row)?, 6, color.stroke_width(1))));
    chart.draw_series(rings).map_err(err)?;
    chart
        .draw_series([
            Circle::new(d.arm[1], 4, DARK.filled()),
            Circle::new(d.arm[0], 4, BLUE.filled()),
            Circle::new(d.arm[2], 4, RED.filled()),
        ])
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Nearest palette entry of each pixel.
struct Quantizer(HashMap<[u8; 3], u8>);

impl Quantizer {
    fn index(&mut self, px: [u8; 3]) -> u8 {
        *self.0.entry(px).or_insert_with(|| {
            let d = |c: &RGBColor| {
                let (r, g, b) = (
                    c.0 as i32 - px[0] as i32,
                    c.1 as i32 - px[1] as i32,
                    c.2 as i32 - px[2] as i32,
                );
                r * r + g * g + b * b
            };
            (0..PALETTE.len())
                .min_by_key(|i| d(&PALETTE[*i]))
                .unwrap_or(0) as u8
        })
    }
}

/// What was written.
#[derive(Debug, Clone, Copy)]
pub struct Written {
    /// frames in the GIF
    pub frames: usize,
    /// sim seconds per second of playback
    pub speed: u32,
    /// the file's size
    pub bytes: u64,
}

/// Renders `track` to the GIF `path`.
pub fn write_gif(track: &Track, title: &str, path: &Path, opts: &Options) -> Result<Written> {
    opts.check()?;
    register_fonts();
    let layout = Layout::new(track, opts.width);
    let (w, h) = (layout.width, layout.height);
    let (w16, h16) = (
        u16::try_from(w).map_err(|e| Error::Invalid(format!("canvas too wide: {e}")))?,
        u16::try_from(h).map_err(|e| Error::Invalid(format!("canvas too tall: {e}")))?,
    );
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let file = std::fs::File::create(path)
        .map_err(Error::io(format!("cannot create {}", path.display())))?;
    let palette: Vec<u8> = PALETTE
        .iter()
        .flat_map(|c| [c.0, c.1, c.2])
        .chain([255, 0, 255]) // the transparent entry, never shown
        .collect();
    let mut enc =
        gif::Encoder::new(std::io::BufWriter::new(file), w16, h16, &palette).map_err(err)?;
    enc.set_repeat(gif::Repeat::Infinite).map_err(err)?;

    let speed = opts.speed_for(track.duration());
    let times = opts.frame_times(track.duration());
    let delay = (100 / opts.fps) as u16;
    let mut rgb = vec![0u8; 3 * (w * h) as usize];
    let mut prev: Option<Vec<u8>> = None;
    let mut q = Quantizer(HashMap::new());
    for (i, t) in times.iter().enumerate() {
        let row = index_at(&track.t, track.t[0] + t).min(track.t.len() - 1);
        draw_frame(track, &layout, row, title, speed, &mut rgb)?;
        let idx: Vec<u8> = rgb
            .chunks_exact(3)
            .map(|p| q.index([p[0], p[1], p[2]]))
            .collect();
        let mut frame = delta(prev.as_deref(), &idx, w as usize, h as usize);
        // the last frame stays up a second before the loop starts over
        frame.delay = if i + 1 == times.len() { 100 } else { delay };
        enc.write_frame(&frame).map_err(err)?;
        prev = Some(idx);
    }
    drop(enc);
    Ok(Written {
        frames: times.len(),
        speed,
        bytes: std::fs::metadata(path)?.len(),
    })
}

/// The frame as the rectangle that differs from `prev`, unchanged pixels transparent.
fn delta(prev: Option<&[u8]>, idx: &[u8], w: usize, h: usize) -> gif::Frame<'static> {
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    match prev {
        None => (x0, y0, x1, y1) = (0, 0, w - 1, h - 1),
        Some(p) => {
            for y in 0..h {
                for x in 0..w {
                    if p[y * w + x] != idx[y * w + x] {
                        (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
                    }
                }
            }
            if x0 > x1 {
                (x0, y0, x1, y1) = (0, 0, 0, 0);
            }
        }
    }
    let mut buf = Vec::with_capacity((x1 - x0 + 1) * (y1 - y0 + 1));
    for y in y0..=y1 {
        for x in x0..=x1 {
            let v = idx[y * w + x];
            buf.push(match prev {
                Some(p) if p[y * w + x] == v => TRANSPARENT_INDEX,
                _ => v,
            });
        }
    }
    gif::Frame {
        left: x0 as u16,
        top: y0 as u16,
        width: (x1 - x0 + 1) as u16,
        height: (y1 - y0 + 1) as u16,
        buffer: buf.into(),
        transparent: Some(TRANSPARENT_INDEX),
        dispose: gif::DisposalMethod::Keep,
        ..gif::Frame::default()
    }
}

/// `<variant>.gif` beside `<variant>.csv`.
pub fn file_name(variant_name: &str) -> String {
    format!("{variant_name}.gif")
}

/// The title of a run's animation: what ran ("case 1, kinematic null-space
/// controller ..."), from the CSV's first header line.
fn title(comments: &[String]) -> Option<String> {
    comments
        .first()
        .map(|c| c.split(" run by ").next().unwrap_or(c).to_owned())
}

/// The GIF of a run just made (`nhwmm run`).
pub fn animate_run(
    run: &nhwmm_studies::master::Run,
    path: &Path,
    opts: &Options,
) -> Result<Written> {
    let track = Track::from_table(&run.table, &run.comments)?;
    let title = title(&run.comments).unwrap_or_else(|| run.variant.name());
    write_gif(&track, &title, path, opts)
}

/// `nhwmm animate`: the GIF of the run in `csv` (default `out`: beside it).
pub fn animate_csv(
    csv: &Path,
    out: Option<&Path>,
    opts: &Options,
) -> Result<(Written, std::path::PathBuf)> {
    let (table, comments) = Table::read_csv(csv)?;
    let track = Track::from_table(&table, &comments).map_err(Error::context(format!(
        "{} is not a run of `nhwmm run`",
        csv.display()
    )))?;
    let out = out
        .map(Path::to_owned)
        .unwrap_or_else(|| csv.with_extension("gif"));
    let title = title(&comments).unwrap_or_else(|| csv.display().to_string());
    Ok((write_gif(&track, &title, &out, opts)?, out))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The frames of a GIF as full palette-index images (each sub-frame composed over
    /// the previous frame, as a viewer shows them), with the palette and the delays.
    pub(super) fn decode(path: &Path) -> (u32, u32, Vec<u8>, Vec<Vec<u8>>, Vec<u16>) {
        let mut o = gif::DecodeOptions::new();
        o.set_color_output(gif::ColorOutput::Indexed);
        let mut d = o.read_info(std::fs::File::open(path).unwrap()).unwrap();
        let (w, h) = (d.width() as usize, d.height() as usize);
        let palette = d.global_palette().unwrap().to_vec();
        let mut canvas = vec![0u8; w * h];
        let (mut frames, mut delays) = (vec![], vec![]);
        while let Some(f) = d.read_next_frame().unwrap() {
            for y in 0..f.height as usize {
                for x in 0..f.width as usize {
                    let v = f.buffer[y * f.width as usize + x];
                    if Some(v) != f.transparent {
                        canvas[(f.top as usize + y) * w + f.left as usize + x] = v;
                    }
                }
            }
            frames.push(canvas.clone());
            delays.push(f.delay);
        }
        (w as u32, h as u32, palette, frames, delays)
    }

    /// A run the tests make: the base drives 0.6 m right, 0.3 m up and turns by
    /// 0.5 rad in `stop` s, the arm swings; points from the robot's kinematics.
    fn synthetic(stop: f64, p: &Params) -> Table {
        let names = [
            "time",
            "NhwmmPlant.x_c",
            "NhwmmPlant.y_c",
            "NhwmmPlant.phi",
            "NhwmmPlant.theta_1",
            "NhwmmPlant.theta_2",
            "NhwmmPlant.x_e",
            "NhwmmPlant.y_e",
            "NhwmmPlant.x_a",
            "NhwmmPlant.y_a",
            "NhwmmController.x_e_d",
            "NhwmmController.y_e_d",
            "NhwmmController.x_a_d",
            "NhwmmController.y_a_d",
        ];
        let mut t = Table::new(names.iter().map(|s| s.to_string()).collect());
        let n = (stop / 1e-3).round() as usize;
        for k in 0..=n {
            let time = k as f64 * 1e-3;
            let s = time / stop;
            let mut q = Coords::zeros();
            q[q::X_C] = 0.6 * s;
            q[q::Y_C] = 0.3 * s;
            q[q::PHI] = 0.5 * s;
            q[q::THETA_1] = 1.0 - s;
            q[q::THETA_2] = -0.5 + s;
            let kin = Kinematics::new(p, &q, &Speeds::zeros());
            let (e, a) = (kin.end_effector.pos, kin.look_ahead.pos);
            t.push(vec![
                time,
                q[0],
                q[1],
                q[2],
                q[5],
                q[6],
                e.x,
                e.y,
                a.x,
                a.y,
                e.x + 0.01,
                e.y,
                a.x,
                a.y - 0.02,
            ]);
        }
        t
    }

    /// Centroid [px] of the pixels of palette colour `c`.
    fn centroid(frame: &[u8], w: u32, palette: &[u8], c: RGBColor) -> (f64, f64) {
        let i = palette
            .chunks(3)
            .position(|p| p == [c.0, c.1, c.2])
            .expect("colour in the palette") as u8;
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
        for (k, v) in frame.iter().enumerate() {
            if *v == i {
                sx += (k as u32 % w) as f64;
                sy += (k as u32 / w) as f64;
                n += 1.0;
            }
        }
        assert!(n > 100.0, "only {n} pixels of the base");
        (sx / n, sy / n)
    }

    #[test]
    fn frames_follow_the_csv() {
        let p = Params::default();
        let table = synthetic(0.5, &p);
        let track = Track::from_table(&table, &[]).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let gif = dir.path().join("run.gif");
        let opts = Options::default();
        let written = write_gif(&track, "a test run", &gif, &opts).unwrap();
        let (w, h, palette, frames, delays) = decode(&gif);

        // 0.5 s at 20 frames per second of real time, and the end
        assert_eq!(opts.speed_for(0.5), 1);
        assert_eq!(frames.len(), 11);
        assert_eq!(written.frames, 11);
        assert!(delays[..10].iter().all(|d| *d == 5), "{delays:?}");
        let layout = Layout::new(&track, WIDTH);
        assert_eq!((w, h), (WIDTH, layout.height));

        // the drawn base sits on the CSV's (x_c, y_c), mapped as the frames are drawn
        let mut seen = vec![];
        for (frame, row) in [(&frames[0], 0), (&frames[10], table.rows.len() - 1)] {
            let r = &table.rows[row];
            let want = layout.pixel((r[1], r[2]));
            let got = centroid(frame, w, &palette, BODY);
            let off = (got.0 - want.0 as f64).hypot(got.1 - want.1 as f64);
            assert!(
                off < 2.0,
                "row {row}: base drawn at {got:?}, CSV says {want:?}"
            );
            seen.push(got);
        }
        // and it moved as the CSV says: 0.6 m right, 0.3 m up (pixel y grows down)
        let (a, b) = (layout.pixel((0.0, 0.0)), layout.pixel((0.6, 0.3)));
        let moved = (seen[1].0 - seen[0].0, seen[1].1 - seen[0].1);
        assert!(((b.0 - a.0) as f64 - moved.0).abs() < 2.0, "{moved:?}");
        assert!(((b.1 - a.1) as f64 - moved.1).abs() < 2.0, "{moved:?}");
        assert!(moved.0 > 50.0 && moved.1 < -20.0, "{moved:?}");
        // middle frames differ from both ends
        assert_ne!(frames[5], frames[0]);
        assert_ne!(frames[5], frames[10]);
    }

    #[test]
    fn long_runs_play_sped_up_at_a_followable_rate() {
        let o = Options::default();
        for (stop, speed, frames) in [(0.5, 1, 11), (5.0, 1, 101), (20.0, 2, 201), (40.0, 4, 201)] {
            assert_eq!(o.speed_for(stop), speed, "{stop} s");
            let t = o.frame_times(stop);
            assert_eq!(t.len(), frames, "{stop} s");
            assert_eq!(t[t.len() - 1], stop);
        }
        // a duration off the frame grid still ends on its last row
        let t = o.frame_times(0.52);
        assert_eq!((t.len(), t[t.len() - 1]), (12, 0.52));
        let bad = Options { fps: 15, ..o };
        assert!(bad
            .check()
            .unwrap_err()
            .to_string()
            .contains("centiseconds"));
    }

    #[test]
    fn the_geometry_comes_from_the_header_and_must_match_the_csv() {
        let p = Params {
            l_1: 0.6,
            ..Params::default()
        };
        let table = synthetic(0.01, &p);
        let e = Track::from_table(&table, &[]).err().expect("other lengths");
        assert!(e.to_string().contains("other lengths"), "{e}");
        let header = ["NhwmmPlant: plant.fmu (GUID x); start values: x_c0=0, L_1=0.6".to_owned()];
        let track = Track::from_table(&table, &header).unwrap();
        assert_eq!(track.params.l_1, 0.6);
        let bad = ["NhwmmPlant: plant.fmu (GUID x); start values: L_1=long".to_owned()];
        assert!(Track::from_table(&table, &bad).is_err());
    }

    #[test]
    fn the_plant_alone_has_no_desired_paths() {
        let mut t = synthetic(0.05, &Params::default());
        t.columns.truncate(10);
        for r in &mut t.rows {
            r.truncate(10);
        }
        t.columns = t
            .columns
            .iter()
            .map(|c| c.replace("NhwmmPlant.", ""))
            .collect();
        let track = Track::from_table(&t, &[]).unwrap();
        assert!(track.ee_d.is_empty() && track.la_d.is_empty());
        let dir = tempfile::tempdir().unwrap();
        let w = write_gif(
            &track,
            "plant",
            &dir.path().join("p.gif"),
            &Options::default(),
        );
        assert_eq!(w.unwrap().frames, 2);
    }

    #[test]
    fn without_a_plant_the_controller_estimates_are_drawn() {
        let p = Params::default();
        let mut t = synthetic(0.01, &p);
        let rename = |c: &str| match c {
            "NhwmmPlant.x_c" => "NhwmmController.x_c_est".into(),
            "NhwmmPlant.y_c" => "NhwmmController.y_c_est".into(),
            "NhwmmPlant.phi" => "NhwmmController.phi_est".into(),
            "NhwmmPlant.theta_1" => "NhwmmController.q_1".into(),
            "NhwmmPlant.theta_2" => "NhwmmController.q_2".into(),
            c => match c.strip_prefix("NhwmmPlant.") {
                Some(point) => format!("NhwmmController.{point}_est"),
                None => c.to_owned(),
            },
        };
        t.columns = t.columns.iter().map(|c| rename(c)).collect();
        // relative angles: q_1 = theta_1 - phi, q_2 = theta_2 - theta_1
        for r in &mut t.rows {
            let (phi, th1, th2) = (r[3], r[4], r[5]);
            r[4] = th1 - phi;
            r[5] = th2 - th1;
        }
        let track = Track::from_table(&t, &[]).unwrap();
        assert_eq!(track.source, "estimated");
    }
}
