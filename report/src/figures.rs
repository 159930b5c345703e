//! The paper's figures 5-7 from our runs: per null-space controller (columns,
//! kinematic beside dynamic) the end-effector and look-ahead paths in the plane
//! (desired dashed, actual solid), their errors over time, and the wheel torques,
//! on shared axes so the columns compare at a glance.

use crate::plot::{bounds, equal_aspect, err, fitting_size, register_fonts, thin, Heading, P};
use nhwmm_studies::coupling::{Boards, Plant};
use nhwmm_studies::error::{bail, Error, Result};
use nhwmm_studies::metrics::TRANSIENT;
use nhwmm_studies::scenario::Variant;
use nhwmm_studies::study::Outcome;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Pixel size: `Full` for results/, `Small` for the PNGs kept in git (docs/img/).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Size {
    /// for results/
    Full,
    /// for docs/img/
    Small,
}

impl Size {
    /// Column width and the heights of the time panels (errors, torques) [px].
    fn column(self) -> (u32, u32, u32) {
        match self {
            Self::Full => (900, 380, 300),
            Self::Small => (520, 240, 190),
        }
    }

    fn font(self, pt: u32) -> u32 {
        match self {
            Self::Full => pt,
            Self::Small => pt * 3 / 4 + 1,
        }
    }

    /// Points per plotted series (thick lines through sub-pixel segments draw ragged).
    fn points(self) -> usize {
        match self {
            Self::Full => 1500,
            Self::Small => 700,
        }
    }
}

/// The figure of a run's variants: `case<N><suffix>.png`, the suffix of
/// [`nhwmm_studies::study::run_suffix`] (`case1.png`, `case1-emulated.png`,
/// `case1-contact.png`, `case1-Kp_B10.png`, `case3-dynamic-stop20.png`, ...).
pub fn file_name(outcomes: &[Outcome]) -> String {
    let variants: Vec<&Variant> = outcomes.iter().map(|o| &o.run.variant).collect();
    match variants.first() {
        Some(v) => format!(
            "case{}{}.png",
            v.case.index(),
            nhwmm_studies::study::run_suffix(&variants)
        ),
        None => "case.png".into(),
    }
}

const RED: RGBColor = RGBColor(214, 39, 40);
const BLUE: RGBColor = RGBColor(31, 119, 180);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const ORANGE: RGBColor = RGBColor(255, 127, 14);

fn case_title(index: i32) -> &'static str {
    match index {
        1 => "Case 1: end-effector line, look-ahead sinusoid",
        2 => "Case 2: end-effector sinusoid, look-ahead line, pulse at 5.5 s",
        _ => "Case 3: concentric circles, look-ahead 0.15 m outside",
    }
}

fn pad(lo: f64, hi: f64, f: f64) -> std::ops::Range<f64> {
    let p = ((hi - lo) * f).max(1e-9);
    lo - p..hi + p
}

/// At most about `n` points that keep every bin's minimum and maximum, so spikes
/// survive the thinning (unlike [`thin`]'s every k-th sample).
fn envelope(t: &[f64], y: &[f64], n: usize) -> Vec<P> {
    let bin = (t.len() / n.max(1)).max(1);
    if bin < 3 {
        return t.iter().copied().zip(y.iter().copied()).collect();
    }
    let mut v = Vec::with_capacity(2 * t.len() / bin + 2);
    for (tc, yc) in t.chunks(bin).zip(y.chunks(bin)) {
        let (mut lo, mut hi) = (0, 0);
        for (i, x) in yc.iter().enumerate() {
            if *x < yc[lo] {
                lo = i;
            }
            if *x > yc[hi] {
                hi = i;
            }
        }
        let (a, b) = if lo < hi { (lo, hi) } else { (hi, lo) };
        v.push((tc[a], yc[a]));
        if b != a {
            v.push((tc[b], yc[b]));
        }
    }
    v
}

fn split(v: &[[f64; 2]]) -> (Vec<f64>, Vec<f64>) {
    v.iter().map(|p| (p[0], p[1])).unzip()
}

fn plane_bounds(outcomes: &[Outcome]) -> (f64, f64, f64, f64) {
    bounds(outcomes.iter().flat_map(|o| {
        let s = &o.signals;
        s.ee.iter()
            .chain(&s.ee_d)
            .chain(&s.la)
            .chain(&s.la_d)
            .map(|p| (p[0], p[1]))
    }))
}

/// Plots the outcomes (one column each) to `path`.
pub fn plot_study(outcomes: &[Outcome], path: &Path, size: Size) -> Result<()> {
    if outcomes.is_empty() {
        bail!("nothing to plot");
    }
    register_fonts();
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    // the plane panel as tall as equal scales need for the paths, within limits
    let (cw, eh, th) = size.column();
    let plane_bounds = plane_bounds(outcomes);
    let aspect = (plane_bounds.3 - plane_bounds.2) / (plane_bounds.1 - plane_bounds.0).max(1e-6);
    let legend_px = 5.0 * 1.3 * size.font(16) as f64 + 16.0;
    let ph = ((cw as f64 - 95.0) * aspect * 1.1 + legend_px + 100.0)
        .clamp(0.45 * cw as f64, 1.15 * cw as f64) as u32;
    let n = outcomes.len() as u32;
    let width = cw * n;
    // headings that fit: the figure's over all columns, one per column
    let title = Heading::new(
        &figure_title(&outcomes[0].run.variant),
        size.font(30),
        width - 20,
    );
    let headings: Vec<Heading> = outcomes
        .iter()
        .map(|o| Heading::new(&column_heading(&o.run.variant), size.font(24), cw - 20))
        .collect();
    let column_header = headings.iter().map(Heading::height).max().unwrap_or(0);
    let height = title.height() + column_header + size.font(2) + ph + eh + 2 * th;
    let mut pixels = vec![0u8; 3 * (width * height) as usize];
    let headers = (&title, headings.as_slice(), column_header);
    draw(
        outcomes,
        &mut pixels,
        (width, height),
        headers,
        (ph, eh, th),
        size,
    )?;
    write_png(path, &pixels, width, height)
}

/// PNG at the best compression with adaptive filters: a third of the size of the
/// bitmap backend's own encoding for these line plots.
fn write_png(path: &Path, rgb: &[u8], width: u32, height: u32) -> Result<()> {
    let file = std::fs::File::create(path)
        .map_err(|e| Error::Invalid(format!("cannot create {}: {e}", path.display())))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Best);
    enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let mut w = enc.write_header().map_err(err)?;
    w.write_image_data(rgb).map_err(err)?;
    w.finish().map_err(err)
}

/// "Case 1: ... — ideal boards, ideal sensing", and every setting that differs from
/// the case's defaults ([`Variant::changes`]: `--set` values, the step, the stop time).
fn figure_title(v: &Variant) -> String {
    let mut setup = match v.boards {
        Boards::Link => "boards over the link (emulator, real time)".to_owned(),
        b => format!("{} boards, {} sensing", b.name(), v.sensing.name()),
    };
    if v.plant != Plant::Ideal {
        setup += &format!(", {}", v.plant.id());
    }
    for c in v.changes() {
        setup += &format!(", {c}");
    }
    format!("{} — {setup}", case_title(v.case.index()))
}

fn column_heading(v: &Variant) -> String {
    format!(
        "{} null-space controller (null_space = {})",
        v.null_space.name(),
        v.null_space.index()
    )
}

/// A chart caption's font, shrunk to the chart's width if it would be cut.
fn caption<DB: DrawingBackend>(
    text: &str,
    area: &DrawingArea<DB, Shift>,
    size: Size,
) -> (&'static str, u32) {
    let w = area.dim_in_pixel().0.saturating_sub(20);
    ("sans-serif", fitting_size(text, size.font(20), w))
}

type Headers<'a> = (&'a Heading, &'a [Heading], u32);

fn draw(
    outcomes: &[Outcome],
    pixels: &mut [u8],
    (width, height): (u32, u32),
    (title, headings, column_header): Headers,
    (ph, eh, th): (u32, u32, u32),
    size: Size,
) -> Result<()> {
    let plane_bounds = plane_bounds(outcomes);
    let root = BitMapBackend::with_buffer(pixels, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let root = title.draw(&root)?;
    let columns = root.split_evenly((1, outcomes.len()));

    let t_end = outcomes[0].signals.t.last().copied().unwrap_or(1.0);
    let errors: Vec<(Vec<f64>, Vec<f64>)> = outcomes
        .iter()
        .map(|o| (o.signals.ee_error(), o.signals.la_error()))
        .collect();
    let floor = errors
        .iter()
        .flat_map(|(e, l)| e.iter().chain(l))
        .copied()
        .filter(|x| *x > 0.0)
        .fold(f64::INFINITY, f64::min)
        .max(1e-11);
    let top = errors
        .iter()
        .flat_map(|(e, l)| e.iter().chain(l))
        .copied()
        .fold(0.0, f64::max)
        .max(floor * 10.0);
    let e_range = 10f64.powf(floor.log10().floor())..10f64.powf(top.log10().ceil());
    let t_split = TRANSIENT.min(t_end);
    let tau_range = |late: bool| {
        let (_, _, lo, hi) = bounds(outcomes.iter().flat_map(|o| {
            let s = &o.signals;
            let i = nhwmm_studies::metrics::index_at(&s.t, t_split);
            let m = s.t.len().saturating_sub(1);
            let r = if late { i.min(m)..m } else { 0..i.min(m) };
            s.tau[0][r.clone()]
                .iter()
                .chain(&s.tau[1][r])
                .map(|y| (0.0, *y))
                .collect::<Vec<_>>()
        }));
        if lo.is_finite() {
            pad(lo, hi, 0.08)
        } else {
            -1.0..1.0
        }
    };
    let (early, late) = (tau_range(false), tau_range(true));

    for (k, (o, area)) in outcomes.iter().zip(columns.iter()).enumerate() {
        headings[k].draw(area)?;
        let (_, area) = area.split_vertically(column_header + size.font(2));
        let (plane, rest) = area.split_vertically(ph);
        let (error_area, rest) = rest.split_vertically(eh);
        let (first, second) = rest.split_vertically(th);
        plot_plane(o, &plane, plane_bounds, size)?;
        plot_errors(o, &errors[k], &error_area, t_end, e_range.clone(), size)?;
        let early_title = format!("Wheel torques, start-up (0 to {t_split} s)");
        plot_torques(o, &first, 0.0..t_split, early.clone(), &early_title, size)?;
        if t_end > t_split {
            let late_title = format!("Wheel torques, tracking ({t_split} to {t_end} s)");
            plot_torques(o, &second, t_split..t_end, late.clone(), &late_title, size)?;
        }
    }
    root.present().map_err(err)?;
    Ok(())
}

fn mesh<'a, DB: DrawingBackend + 'a, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    x: &str,
    y: &str,
    size: Size,
) -> Result<()>
where
    X: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    chart
        .configure_mesh()
        .x_desc(x)
        .y_desc(y)
        .y_labels(7)
        .label_style(("sans-serif", size.font(16)))
        .axis_desc_style(("sans-serif", size.font(18)))
        .light_line_style(TRANSPARENT)
        .draw()
        .map_err(err)
}

fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    size: Size,
) -> Result<()> {
    chart
        .configure_series_labels()
        .label_font(("sans-serif", size.font(16)))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(position)
        .draw()
        .map_err(err)
}

const PLANE: &str = "Paths in the plane (desired dashed, actual solid)";

fn plot_plane<DB: DrawingBackend>(
    o: &Outcome,
    area: &DrawingArea<DB, Shift>,
    b: (f64, f64, f64, f64),
    size: Size,
) -> Result<()> {
    let (w, h) = area.dim_in_pixel();
    let (pw, ph) = (w as f64 - 95.0, h as f64 - 90.0);
    // room below the paths for the legend (4 entries), in metres at equal scales
    let legend_px = 5.0 * 1.3 * size.font(16) as f64 + 16.0;
    let scale = ((b.1 - b.0) / pw).max((b.3 - b.2) / (ph - legend_px).max(1.0));
    let (xr, yr) = equal_aspect((b.0, b.1, b.2 - legend_px * scale, b.3), pw, ph);
    let mut chart = ChartBuilder::on(area)
        .caption(PLANE, caption(PLANE, area, size))
        .margin(10)
        .margin_right(28)
        .x_label_area_size(size.font(50))
        .y_label_area_size(size.font(70))
        .build_cartesian_2d(xr, yr)
        .map_err(err)?;
    mesh(&mut chart, "x [m]", "y [m]", size)?;
    let s = &o.signals;
    let actual = if s.source == "plant" {
        "actual"
    } else {
        "estimated"
    };
    let n = size.points();
    let series: [(&[[f64; 2]], RGBColor, bool, String); 4] = [
        (&s.ee_d, RED, true, "end-effector, desired".into()),
        (&s.ee, RED, false, format!("end-effector, {actual}")),
        (&s.la_d, BLUE, true, "look-ahead point, desired".into()),
        (&s.la, BLUE, false, format!("look-ahead point, {actual}")),
    ];
    for (points, color, dashed, label) in series {
        let (x, y) = split(points);
        let pts = thin(&x, &y, n);
        if dashed {
            chart
                .draw_series(DashedLineSeries::new(
                    pts,
                    8,
                    6,
                    color.mix(0.8).stroke_width(2),
                ))
                .map_err(err)?
                .label(label)
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (10, 0)], color.stroke_width(2))
                        + PathElement::new(vec![(16, 0), (26, 0)], color.stroke_width(2))
                });
        } else {
            chart
                .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                .map_err(err)?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 26, y)], color.stroke_width(3))
                });
        }
    }
    // start points
    let starts: Vec<(P, RGBColor)> = vec![
        ((s.ee[0][0], s.ee[0][1]), RED),
        ((s.la[0][0], s.la[0][1]), BLUE),
    ];
    chart
        .draw_series(starts.iter().map(|(p, c)| Circle::new(*p, 5, c.filled())))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(
            EmptyElement::at(starts[0].0)
                + Text::new("t = 0", (8, 4), ("sans-serif", size.font(15)).into_font()),
        ))
        .map_err(err)?;
    legend(&mut chart, SeriesLabelPosition::LowerRight, size)
}

fn plot_errors<DB: DrawingBackend>(
    o: &Outcome,
    (ee, la): &(Vec<f64>, Vec<f64>),
    area: &DrawingArea<DB, Shift>,
    t_end: f64,
    range: std::ops::Range<f64>,
    size: Size,
) -> Result<()> {
    let s = &o.signals;
    let (lo, hi) = (range.start, range.end);
    let text = format!(
        "Tracking errors |desired - {}| (log scale)",
        if s.source == "plant" {
            "actual"
        } else {
            "estimated"
        }
    );
    let mut chart = ChartBuilder::on(area)
        .caption(&text, caption(&text, area, size))
        .margin(10)
        .margin_right(28)
        .x_label_area_size(size.font(50))
        .y_label_area_size(size.font(70))
        .build_cartesian_2d(0.0..t_end, range.log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc("error [m]")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style(("sans-serif", size.font(16)))
        .axis_desc_style(("sans-serif", size.font(18)))
        .light_line_style(TRANSPARENT)
        .draw()
        .map_err(err)?;
    let n = size.points();
    for (e, color, label) in [(ee, RED, "end-effector"), (la, BLUE, "look-ahead point")] {
        let clipped: Vec<f64> = e.iter().map(|x| x.max(lo)).collect();
        chart
            .draw_series(LineSeries::new(
                envelope(&s.t, &clipped, n),
                color.stroke_width(1),
            ))
            .map_err(err)?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 26, y)], color.stroke_width(3))
            });
    }
    let grey = RGBColor(130, 130, 130);
    chart
        .draw_series(DashedLineSeries::new(
            [(TRANSIENT, lo), (TRANSIENT, hi)],
            5,
            5,
            grey.stroke_width(1),
        ))
        .map_err(err)?
        .label(format!("end of transient (t = {TRANSIENT} s)"))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 26, y)], grey.stroke_width(1)));
    legend(&mut chart, SeriesLabelPosition::UpperRight, size)
}

fn plot_torques<DB: DrawingBackend>(
    o: &Outcome,
    area: &DrawingArea<DB, Shift>,
    times: std::ops::Range<f64>,
    range: std::ops::Range<f64>,
    title: &str,
    size: Size,
) -> Result<()> {
    let s = &o.signals;
    let mut chart = ChartBuilder::on(area)
        .caption(title, caption(title, area, size))
        .margin(10)
        .margin_right(28)
        .x_label_area_size(size.font(50))
        .y_label_area_size(size.font(70))
        .build_cartesian_2d(times.clone(), range)
        .map_err(err)?;
    mesh(&mut chart, "t [s]", "torque [N.m]", size)?;
    // the rows of this window; the last row's torques were never applied
    let a = nhwmm_studies::metrics::index_at(&s.t, times.start);
    let m =
        (nhwmm_studies::metrics::index_at(&s.t, times.end) + 1).min(s.t.len().saturating_sub(1));
    let n = size.points();
    for (tau, color, label) in [
        (&s.tau[0], GREEN, "tau_R (right wheel)"),
        (&s.tau[1], ORANGE, "tau_L (left wheel)"),
    ] {
        chart
            .draw_series(LineSeries::new(
                envelope(&s.t[a..m], &tau[a..m], n),
                color.stroke_width(1),
            ))
            .map_err(err)?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 26, y)], color.stroke_width(3))
            });
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight, size)
}

/// The contact plant's slip figure: per run (one column each, same axes) over
/// `times`: each wheel's slip velocity, with the rows where `slipping` is set marked
/// along the bottom, its normal force, and the wheel torques. `headings` name the
/// columns; runs without contact outputs are refused.
pub fn plot_slip(
    runs: &[(&Outcome, String)],
    times: std::ops::Range<f64>,
    title: &str,
    path: &Path,
    size: Size,
) -> Result<()> {
    if runs.is_empty() {
        bail!("nothing to plot");
    }
    let contact: Vec<&nhwmm_studies::metrics::ContactSignals> = runs
        .iter()
        .map(|(o, _)| {
            o.signals.contact.as_ref().ok_or_else(|| {
                Error::Invalid(format!("{} has no contact outputs", o.run.variant.name()))
            })
        })
        .collect::<Result<_>>()?;
    register_fonts();
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let (cw, eh, th) = size.column();
    let n = runs.len() as u32;
    let width = cw * n;
    let title = Heading::new(title, size.font(30), width - 20);
    let headings: Vec<Heading> = runs
        .iter()
        .map(|(_, h)| Heading::new(h, size.font(24), cw - 20))
        .collect();
    let column_header = headings.iter().map(Heading::height).max().unwrap_or(0);
    let height = title.height() + column_header + size.font(2) + eh + 2 * th;
    let mut pixels = vec![0u8; 3 * (width * height) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = title.draw(&root)?;
        let columns = root.split_evenly((1, runs.len()));
        let window = |o: &Outcome| {
            let t = &o.signals.t;
            let a = nhwmm_studies::metrics::index_at(t, times.start);
            let m = (nhwmm_studies::metrics::index_at(t, times.end) + 1).min(t.len());
            a..m
        };
        let range = |f: &dyn Fn(usize) -> Vec<f64>| {
            let (_, _, lo, hi) =
                bounds((0..runs.len()).flat_map(|k| f(k).into_iter().map(|y| (0.0, y))));
            match (lo.is_finite(), hi > lo) {
                (true, true) => pad(lo, hi, 0.08),
                (true, false) => pad(lo, lo + 1e-6, 0.08),
                _ => pad(0.0, 1e-6, 0.08),
            }
        };
        let slip_range = range(&|k| {
            let w = window(runs[k].0);
            let c = contact[k];
            c.slip_velocity[0][w.clone()]
                .iter()
                .chain(&c.slip_velocity[1][w])
                .map(|v| v.abs())
                .chain([0.0])
                .collect()
        });
        let force_range = range(&|k| {
            let w = window(runs[k].0);
            let c = contact[k];
            c.normal_force[0][w.clone()]
                .iter()
                .chain(&c.normal_force[1][w])
                .copied()
                .collect()
        });
        let tau_range = range(&|k| {
            let s = &runs[k].0.signals;
            let w = window(runs[k].0);
            let w = w.start..w.end.min(s.t.len().saturating_sub(1));
            s.tau[0][w.clone()]
                .iter()
                .chain(&s.tau[1][w])
                .copied()
                .collect()
        });
        for (k, ((o, _), area)) in runs.iter().zip(columns.iter()).enumerate() {
            headings[k].draw(area)?;
            let (_, area) = area.split_vertically(column_header + size.font(2));
            let (slip_area, rest) = area.split_vertically(eh);
            let (force_area, tau_area) = rest.split_vertically(th);
            let w = window(o);
            let c = contact[k];
            let t = &o.signals.t[w.clone()];
            let abs = |v: &[f64]| v[w.clone()].iter().map(|x| x.abs()).collect::<Vec<_>>();
            let slipping: Vec<P> = t
                .iter()
                .zip(&c.slipping[w.clone()])
                .filter(|(_, s)| **s)
                .map(|(t, _)| (*t, slip_range.start))
                .collect();
            let mut chart = ChartBuilder::on(&slip_area)
                .caption(
                    "Wheel slip speeds slip_R, slip_L (rows with slipping marked at the bottom)",
                    caption(
                        "Wheel slip speeds slip_R, slip_L (rows with slipping marked at the bottom)",
                        &slip_area,
                        size,
                    ),
                )
                .margin(10)
                .margin_right(28)
                .x_label_area_size(size.font(50))
                .y_label_area_size(size.font(70))
                .build_cartesian_2d(times.clone(), slip_range.clone())
                .map_err(err)?;
            mesh(&mut chart, "t [s]", "slip speed [m/s]", size)?;
            let np = size.points();
            for (v, color, label) in [
                (abs(&c.slip_velocity[0]), GREEN, "right wheel"),
                (abs(&c.slip_velocity[1]), ORANGE, "left wheel"),
            ] {
                chart
                    .draw_series(LineSeries::new(envelope(t, &v, np), color.stroke_width(1)))
                    .map_err(err)?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 26, y)], color.stroke_width(3))
                    });
            }
            chart
                .draw_series(
                    slipping
                        .iter()
                        .map(|p| Rectangle::new([*p, *p], RED.stroke_width(3))),
                )
                .map_err(err)?
                .label("slipping")
                .legend(|(x, y)| Rectangle::new([(x, y - 3), (x + 26, y + 3)], RED.filled()));
            legend(&mut chart, SeriesLabelPosition::UpperRight, size)?;

            let mut chart = ChartBuilder::on(&force_area)
                .caption(
                    "Wheel normal forces",
                    caption("Wheel normal forces", &force_area, size),
                )
                .margin(10)
                .margin_right(28)
                .x_label_area_size(size.font(50))
                .y_label_area_size(size.font(70))
                .build_cartesian_2d(times.clone(), force_range.clone())
                .map_err(err)?;
            mesh(&mut chart, "t [s]", "normal force [N]", size)?;
            for (v, color, label) in [
                (&c.normal_force[0], GREEN, "right wheel"),
                (&c.normal_force[1], ORANGE, "left wheel"),
            ] {
                chart
                    .draw_series(LineSeries::new(
                        envelope(t, &v[w.clone()], np),
                        color.stroke_width(1),
                    ))
                    .map_err(err)?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 26, y)], color.stroke_width(3))
                    });
            }
            legend(&mut chart, SeriesLabelPosition::UpperRight, size)?;
            plot_torques(
                o,
                &tau_area,
                times.clone(),
                tau_range.clone(),
                "Wheel torques",
                size,
            )?;
        }
        root.present().map_err(err)?;
    }
    write_png(path, &pixels, width, height)
}
