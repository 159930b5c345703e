//! PNG plots (plotters, bitmap backend). The machine has no system fonts, so the text
//! is drawn with DejaVu Sans embedded from the `dejavu` crate (plotters' `ab_glyph`
//! font path).

use crate::animate::{outline, Drawing};
use nhwmm_robot::kinematics::q as kq;
use nhwmm_robot::Coords;
use nhwmm_studies::error::{Error, Result};
use nhwmm_studies::simulate::Geometry;
use nhwmm_studies::table::Table;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::Once;

/// Registers the embedded font as "sans-serif" (once per process).
pub fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// The largest font size up to `px` (down to 8) at which `text` is at most `width`
/// pixels wide, measured with the font the figures draw with.
pub fn fitting_size(text: &str, px: u32, width: u32) -> u32 {
    register_fonts();
    let mut s = px;
    while s > 8 {
        match ("sans-serif", s).into_font().box_size(text) {
            Ok((w, _)) if w > width => s -= 1,
            _ => break,
        }
    }
    s
}

/// A heading that fits its width: one line at `px` if it fits, else broken in two
/// (at " — " if there is one, else at the space that balances the lines), shrunk
/// only if two lines at `px` do not fit either.
pub struct Heading {
    /// one or two lines
    pub lines: Vec<String>,
    /// the font size [px]
    pub px: u32,
}

impl Heading {
    /// `text` at `px`, fitted to `width` [px].
    pub fn new(text: &str, px: u32, width: u32) -> Self {
        let fits = |t: &str| fitting_size(t, px, width) == px;
        if fits(text) {
            return Self {
                lines: vec![text.to_owned()],
                px,
            };
        }
        let wide = |t: &str| {
            ("sans-serif", px)
                .into_font()
                .box_size(t)
                .map_or(0, |s| s.0)
        };
        let (a, b) = match text.split_once(" — ") {
            Some((a, b)) => (a.to_owned(), b.to_owned()),
            None => text
                .match_indices(' ')
                .map(|(i, _)| (text[..i].to_owned(), text[i + 1..].to_owned()))
                .min_by_key(|(a, b)| wide(a).max(wide(b)))
                .unwrap_or((text.to_owned(), String::new())),
        };
        let px = fitting_size(&a, px, width).min(fitting_size(&b, px, width));
        Self {
            lines: vec![a, b],
            px,
        }
    }

    /// Pixels the heading takes.
    pub fn height(&self) -> u32 {
        self.lines.len() as u32 * self.px * 4 / 3
    }

    /// Draws the heading centred at the top of `area`; returns the area below it.
    pub fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<DrawingArea<DB, plotters::coord::Shift>> {
        use plotters::style::text_anchor::{HPos, Pos, VPos};
        let (w, _) = area.dim_in_pixel();
        let font = ("sans-serif", self.px)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top));
        let step = (self.px * 4 / 3) as i32;
        for (k, line) in self.lines.iter().enumerate() {
            area.draw_text(line, &font, (w as i32 / 2, k as i32 * step + step / 8))
                .map_err(err)?;
        }
        Ok(area.split_vertically(self.height()).1)
    }
}

pub(crate) fn err<E: std::fmt::Display>(e: E) -> Error {
    Error::plot(e)
}

pub(crate) type P = (f64, f64);

/// At most about `n` evenly spaced points of `x`, `y` (and always the last one): thick
/// lines through thousands of sub-pixel segments draw ragged.
pub(crate) fn thin(x: &[f64], y: &[f64], n: usize) -> Vec<P> {
    let stride = x.len().div_ceil(n.max(1)).max(1);
    let mut v: Vec<P> = x
        .iter()
        .zip(y)
        .step_by(stride)
        .map(|(a, b)| (*a, *b))
        .collect();
    if let (Some(a), Some(b)) = (x.last(), y.last()) {
        if x.len() > 1 && (x.len() - 1) % stride != 0 {
            v.push((*a, *b));
        }
    }
    v
}

/// The robot at one row, drawn as in the animations ([`crate::animate::outline`]).
fn sketch(g: &Geometry, x: f64, y: f64, phi: f64, th1: f64, th2: f64) -> Drawing {
    let mut q = Coords::zeros();
    q[kq::X_C] = x;
    q[kq::Y_C] = y;
    q[kq::PHI] = phi;
    q[kq::THETA_1] = th1;
    q[kq::THETA_2] = th2;
    outline(&g.params(), &q)
}

pub(crate) fn bounds(points: impl Iterator<Item = P>) -> (f64, f64, f64, f64) {
    let mut b = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in points {
        if x.is_finite() && y.is_finite() {
            b = (b.0.min(x), b.1.max(x), b.2.min(y), b.3.max(y));
        }
    }
    b
}

/// Ranges around `b` with equal scale on both axes for a `w` x `h` pixel plot area.
pub(crate) fn equal_aspect(
    b: (f64, f64, f64, f64),
    w: f64,
    h: f64,
) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let (cx, cy) = ((b.0 + b.1) / 2.0, (b.2 + b.3) / 2.0);
    let (mut sx, mut sy) = ((b.1 - b.0).max(1e-3) * 1.12, (b.3 - b.2).max(1e-3) * 1.12);
    if sx / sy > w / h {
        sy = sx * h / w;
    } else {
        sx = sy * w / h;
    }
    (cx - sx / 2.0..cx + sx / 2.0, cy - sy / 2.0..cy + sy / 2.0)
}

/// The plant run: the paths in the plane (base CM, look-ahead point, end-effector,
/// with the robot drawn at the first and last row) beside the joint rates and the
/// kinetic energy over time.
/// Axes, labels and a light grid, the same on every chart of the plant figure.
fn mesh<'a, DB: DrawingBackend + 'a, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    x: &str,
    y: &str,
) -> Result<()>
where
    X: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    chart
        .configure_mesh()
        .x_desc(x)
        .y_desc(y)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)
}

/// The PNG of a plant run (`nhwmm simulate-plant`): the robot's path in the plane,
/// its rates and its kinetic energy, titled `title`.
pub fn plot_plant(table: &Table, g: &Geometry, path: &Path, title: &str) -> Result<()> {
    register_fonts();
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let col = |n: &str| table.column(n);
    let t = col("time")?;
    let (xc, yc, xa, ya, xe, ye) = (
        col("x_c")?,
        col("y_c")?,
        col("x_a")?,
        col("y_a")?,
        col("x_e")?,
        col("y_e")?,
    );
    let (phi, th1, th2) = (col("phi")?, col("theta_1")?, col("theta_2")?);
    let last = t.len() - 1;
    let sketches = [0, last].map(|k| sketch(g, xc[k], yc[k], phi[k], th1[k], th2[k]));

    let (width, height) = (1600u32, 1000u32);
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let root = Heading::new(title, 26, width - 20).draw(&root)?;
    let (left, right) = root.split_horizontally(900);

    // the plane
    let pts = xc
        .iter()
        .zip(&yc)
        .chain(xa.iter().zip(&ya))
        .chain(xe.iter().zip(&ye))
        .map(|(x, y)| (*x, *y))
        .chain(sketches.iter().flat_map(|s| {
            s.body
                .iter()
                .copied()
                .chain(s.wheels.iter().flatten().copied())
                .chain(s.arm.iter().copied())
        }));
    let (xr, yr) = equal_aspect(bounds(pts), 900.0 - 20.0 - 75.0, 960.0 - 20.0 - 55.0 - 40.0);
    let mut plane = ChartBuilder::on(&left)
        .caption("Paths in the plane (world frame)", ("sans-serif", 22))
        .margin(10)
        .x_label_area_size(55)
        .y_label_area_size(75)
        .build_cartesian_2d(xr, yr)
        .map_err(err)?;
    mesh(&mut plane, "x [m]", "y [m]")?;
    let grey = RGBColor(120, 120, 120);
    for (k, s) in sketches.iter().enumerate() {
        let shade = if k == 0 {
            RGBColor(170, 170, 170)
        } else {
            RGBColor(40, 40, 40)
        };
        let mut body = s.body.to_vec();
        body.push(s.body[0]);
        plane
            .draw_series(LineSeries::new(body, shade.stroke_width(2)))
            .map_err(err)?;
        plane
            .draw_series(LineSeries::new(s.axle.to_vec(), shade.stroke_width(1)))
            .map_err(err)?;
        plane
            .draw_series(
                s.wheels
                    .iter()
                    .map(|w| Polygon::new(w.to_vec(), shade.filled())),
            )
            .map_err(err)?;
        plane
            .draw_series(LineSeries::new(s.arm.to_vec(), shade.stroke_width(4)))
            .map_err(err)?;
        plane
            .draw_series(s.arm.iter().map(|p| Circle::new(*p, 5, shade.filled())))
            .map_err(err)?;
    }
    let series: [(&str, &[f64], &[f64], RGBColor); 3] = [
        ("base CM (x_c, y_c)", &xc, &yc, RGBColor(31, 119, 180)),
        ("look-ahead / joint 1 (x_a, y_a)", &xa, &ya, grey),
        ("end-effector (x_e, y_e)", &xe, &ye, RGBColor(214, 39, 40)),
    ];
    for (label, x, y, color) in series {
        plane
            .draw_series(LineSeries::new(thin(x, y, 600), color.stroke_width(2)))
            .map_err(err)?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
            });
    }
    plane
        .draw_series([0, last].map(|k| {
            EmptyElement::at((xe[k], ye[k]))
                + Text::new(
                    format!("t = {:.3} s", t[k]),
                    (10, -20),
                    ("sans-serif", 16).into_font(),
                )
        }))
        .map_err(err)?;
    plane
        .configure_series_labels()
        .label_font(("sans-serif", 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(err)?;

    // over time
    let (top, bottom) = right.split_vertically(480);
    let t_range = t[0]..t[last].max(t[0] + 1e-9);
    let rates: Vec<(&str, Vec<f64>, RGBColor)> = vec![
        ("dtheta_R", col("dtheta_R")?, RGBColor(31, 119, 180)),
        ("dtheta_L", col("dtheta_L")?, RGBColor(255, 127, 14)),
        ("dtheta_1", col("dtheta_1")?, RGBColor(44, 160, 44)),
        ("dtheta_2", col("dtheta_2")?, RGBColor(148, 103, 189)),
    ];
    let (_, _, lo, hi) = bounds(
        rates
            .iter()
            .flat_map(|(_, v, _)| v.iter().map(|y| (0.0, *y))),
    );
    let pad = ((hi - lo) * 0.08).max(1e-6);
    let mut chart = ChartBuilder::on(&top)
        .caption("Wheel and link rates", ("sans-serif", 22))
        .margin(10)
        .x_label_area_size(50)
        .y_label_area_size(75)
        .build_cartesian_2d(t_range.clone(), lo - pad..hi + pad)
        .map_err(err)?;
    mesh(&mut chart, "t [s]", "rate [rad/s]")?;
    for (label, v, color) in &rates {
        let color = *color;
        chart
            .draw_series(LineSeries::new(thin(&t, v, 1000), color.stroke_width(2)))
            .map_err(err)?
            .label(*label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
            });
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(err)?;

    let ke = col("kinetic_energy")?;
    let (_, _, lo, hi) = bounds(ke.iter().map(|y| (0.0, *y)));
    let pad = ((hi - lo) * 0.08).max(1e-9);
    let mut chart = ChartBuilder::on(&bottom)
        .caption("Kinetic energy", ("sans-serif", 22))
        .margin(10)
        .x_label_area_size(50)
        .y_label_area_size(75)
        .build_cartesian_2d(t_range, lo - pad..hi + pad)
        .map_err(err)?;
    mesh(&mut chart, "t [s]", "kinetic_energy [J]")?;
    chart
        .draw_series(LineSeries::new(
            thin(&t, &ke, 1000),
            RGBColor(214, 39, 40).stroke_width(2),
        ))
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn width(text: &str, px: u32) -> u32 {
        register_fonts();
        ("sans-serif", px).into_font().box_size(text).unwrap().0
    }

    #[test]
    fn headings_fit_their_width() {
        let short = Heading::new("Kinetic energy", 22, 600);
        assert_eq!((short.lines.len(), short.px), (1, 22));
        // the link figure's title on one 900 px column was cut at both edges
        let title = "Case 3: concentric circles, look-ahead 0.15 m outside — boards over the link (emulator, real time)";
        assert!(width(title, 30) > 880);
        let h = Heading::new(title, 30, 880);
        assert_eq!(h.lines.len(), 2);
        assert_eq!(h.lines[1], "boards over the link (emulator, real time)");
        assert!(h.lines.iter().all(|l| width(l, h.px) <= 880));
        assert_eq!(h.height(), 2 * h.px * 4 / 3);
        // no dash: broken at a space; too long even in two lines: shrunk
        let h = Heading::new("word ".repeat(14).trim_end(), 20, 300);
        assert_eq!(h.lines.len(), 2);
        assert!(h.px < 20 && h.lines.iter().all(|l| width(l, h.px) <= 300));
        assert_eq!(fitting_size("x", 20, 1000), 20);
    }
}
