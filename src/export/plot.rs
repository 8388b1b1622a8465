//! `state.png`: pupil diameter, lid edges and defocus over time, in three panels with labelled axes.
//! Text uses the embedded DejaVu Sans (see `assets/DejaVuSans-LICENSE.txt`), so no system fonts are needed.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

use crate::error::Error;
use crate::export::state::PlotEnvelope;

const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// One panel: title, y-axis label, and its lines (name, colour, points (time s, value)).
type Panel<'a> = (&'a str, &'a str, Vec<(&'a str, RGBColor, Vec<(f64, f64)>)>);

/// Plot width and height in pixels.
pub const PLOT_SIZE: (u32, u32) = (1200, 960);

/// Registers the embedded font (once) and returns the error maker of a plot written to `path`.
fn encoder(path: &Path) -> impl Fn(&dyn std::fmt::Display) -> Error + '_ {
    REGISTER.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
    move |e: &dyn std::fmt::Display| Error::Encode {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Renders the state plot to PNG bytes.
pub fn state_plot_png(states: &PlotEnvelope, path: &Path) -> Result<Vec<u8>, Error> {
    let encode = encoder(path);
    let (w, h) = PLOT_SIZE;
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| encode(&e))?;
        let panels = root.split_evenly((3, 1));
        let t_end = states.end_time_s().max(1e-3);
        let series: [Panel; 3] = [
            (
                "Pupil",
                "diameter (mm)",
                vec![
                    ("pupil", BLUE, states.line(0)),
                    ("mean", RGBColor(120, 120, 120), states.line(1)),
                ],
            ),
            (
                "Eyelids",
                "edge height (mm)",
                vec![
                    ("upper lid", RED, states.line(2)),
                    ("lower lid", RGBColor(0, 140, 0), states.line(3)),
                ],
            ),
            (
                "Defocus",
                "defocus (D)",
                vec![("refractive error + accommodation", MAGENTA, states.line(4))],
            ),
        ];
        for (panel, (title, y_label, lines)) in panels.iter().zip(series.iter()) {
            let finite = lines
                .iter()
                .flat_map(|l| l.2.iter().map(|p| p.1))
                .filter(|v| v.is_finite());
            let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
            let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
            let pad = ((hi - lo) * 0.1).max(1e-3);
            let mut chart = ChartBuilder::on(panel)
                .caption(*title, ("sans-serif", 24))
                .margin(12)
                .x_label_area_size(44)
                .y_label_area_size(72)
                .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))
                .map_err(|e| encode(&e))?;
            chart
                .configure_mesh()
                .x_desc("time (s)")
                .y_desc(*y_label)
                .label_style(("sans-serif", 16))
                .axis_desc_style(("sans-serif", 18))
                .draw()
                .map_err(|e| encode(&e))?;
            for (name, colour, points) in lines {
                let colour = *colour;
                chart
                    .draw_series(LineSeries::new(
                        points.iter().copied().filter(|p| p.1.is_finite()),
                        colour.stroke_width(2),
                    ))
                    .map_err(|e| encode(&e))?
                    .label(*name)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 16))
                .draw()
                .map_err(|e| encode(&e))?;
        }
        root.present().map_err(|e| encode(&e))?;
    }
    crate::io::png::png_rgb8(w, h, rgb, path)
}

/// One line of a log–log plot: name, colour, dashed, points (x, y) with x, y > 0.
pub type LogLine<'a> = (&'a str, RGBColor, bool, Vec<(f64, f64)>);

/// A log–log plot of radial PSF profiles (angle in degrees against density in sr⁻¹) to PNG bytes: the
/// `scatter-budget --plot` figure of the composite PSF against CIE 180.
pub fn radial_plot_png(title: &str, lines: &[LogLine], path: &Path) -> Result<Vec<u8>, Error> {
    let encode = encoder(path);
    let (w, h) = (1200u32, 800u32);
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| encode(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 24))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(84)
            .build_cartesian_2d((0.05f64..100f64).log_scale(), (1e-3f64..1e6f64).log_scale())
            .map_err(|e| encode(&e))?;
        chart
            .configure_mesh()
            .x_desc("angle from the source (degrees)")
            .y_desc("PSF (sr⁻¹, fraction of the light per steradian)")
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .draw()
            .map_err(|e| encode(&e))?;
        for (name, colour, dashed, points) in lines {
            let colour = *colour;
            let points = points
                .iter()
                .copied()
                .filter(|p| p.0 >= 0.05 && p.1 >= 1e-3 && p.1.is_finite());
            let style = colour.stroke_width(if *dashed { 2 } else { 3 });
            let series = if *dashed {
                chart.draw_series(DashedLineSeries::new(points, 8, 6, style))
            } else {
                chart.draw_series(LineSeries::new(points, style))
            };
            series
                .map_err(|e| encode(&e))?
                .label(*name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 16))
            .draw()
            .map_err(|e| encode(&e))?;
        root.present().map_err(|e| encode(&e))?;
    }
    crate::io::png::png_rgb8(w, h, rgb, path)
}
