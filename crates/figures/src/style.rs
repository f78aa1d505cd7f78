//! The look shared by every figure: font, palette, grid-line colours, text sizes and
//! figure sizes. A figure takes its style from here, never from its own literals.

use std::path::Path;
use std::sync::OnceLock;

use plotters::chart::{ChartBuilder, MeshStyle};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::prelude::{DrawingArea, DrawingAreaErrorKind, DrawingBackend, Text};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, IntoFont, RGBAColor, RGBColor, TextStyle, register_font};

use crate::FigureError;

/// Font family every figure names; [`use_bundled_font`] binds it to the bundled DejaVu Sans.
pub const FONT: &str = "sans-serif";

/// DejaVu Sans (Bitstream Vera licence, see `assets/fonts/DejaVuSans-LICENSE.txt`), compiled
/// into the binary so that drawing needs no system font or font library.
static FONT_BYTES: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// Registers the bundled font as [`FONT`] with plotters' pure-Rust rasteriser, once per
/// process; every drawing function calls it before it draws text. `figure` names the file
/// being drawn in the error (which only a corrupt bundled font could cause).
pub fn use_bundled_font(figure: &Path) -> Result<(), FigureError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok());
    if ok {
        Ok(())
    } else {
        Err(FigureError::drawing(
            figure,
            "the bundled font assets/fonts/DejaVuSans.ttf cannot be parsed",
        ))
    }
}

/// How far below its anchor text must be placed so that it looks centred there: plotters'
/// pure-Rust rasteriser puts the glyphs of DejaVu Sans about 0.22 × the size higher than
/// its layout box says. Text a figure places itself (titles, legends) adds this.
pub fn text_drop(px: u32) -> i32 {
    (0.22 * px as f64).round() as i32
}

/// Draws `title` centred in a band of `px`-px text at the top of `area`; returns the rest.
pub fn titled<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    px: u32,
) -> Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    let band = px * 3 / 2 + 6;
    let (top, rest) = area.split_vertically(band);
    let style = TextStyle::from((FONT, px).into_font()).pos(Pos::new(HPos::Center, VPos::Center));
    let centre = (
        top.dim_in_pixel().0 as i32 / 2,
        band as i32 / 2 + text_drop(px),
    );
    top.draw(&Text::new(title.to_string(), centre, style))?;
    Ok(rest)
}

/// Figure background.
pub const BACKGROUND: RGBColor = RGBColor(255, 255, 255);

/// Text of labels drawn inside a chart.
pub const TEXT: RGBColor = RGBColor(0, 0, 0);

/// Series colours, assigned by a series' position in the input: eight hues far apart on a
/// white background (Tableau's blue, orange, green, red, purple, brown, cyan and olive; its
/// pink and grey are left out, too close to purple and to the grey reference lines).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
];

/// The colour of the `k`-th series (the palette repeats after eight).
pub fn series_colour(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

/// How a line is stroked.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Dash {
    /// A continuous line.
    Solid,
    /// Medium dashes.
    Dashed,
    /// Short dots.
    Dotted,
    /// Long dashes.
    LongDashed,
}

impl Dash {
    /// The styles in the order series take them.
    pub const ALL: [Dash; 4] = [Dash::Solid, Dash::Dashed, Dash::Dotted, Dash::LongDashed];

    /// (dash, gap) lengths in px for a line `width` px wide; `None` = solid.
    pub fn pattern(self, width: u32) -> Option<(u32, u32)> {
        let w = width.max(1);
        match self {
            Self::Solid => None,
            Self::Dashed => Some((9 * w, 5 * w)),
            Self::Dotted => Some((2 * w + 1, 3 * w + 1)),
            Self::LongDashed => Some((22 * w, 6 * w)),
        }
    }
}

/// The look of one series: its colour and its line style.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SeriesStyle {
    /// The line colour.
    pub colour: RGBColor,
    /// The line style.
    pub dash: Dash,
}

/// The look of the `k`-th series. Colour and line style both change from one series to the
/// next, and each round of eight colours shifts the styles by one, so the first 32 series
/// all differ in (colour, style) and neighbours differ in both.
pub fn series_style(k: usize) -> SeriesStyle {
    let n = PALETTE.len();
    SeriesStyle {
        colour: series_colour(k),
        dash: Dash::ALL[(k + k / n) % Dash::ALL.len()],
    }
}

/// Colour of the reference in pose figures (drawn dashed).
pub const REFERENCE_COLOUR: RGBColor = RGBColor(0, 0, 0);

/// Colour of reference lines such as the actuator force limit.
pub const LIMIT_COLOUR: RGBColor = RGBColor(60, 60, 60);

/// Minor grid lines of 2-D charts.
pub const MESH_LIGHT: RGBColor = RGBColor(235, 235, 235);

/// Major grid lines of 2-D charts.
pub const MESH_BOLD: RGBColor = RGBColor(205, 205, 205);

/// Grid lines on the panes of 3-D charts (black at 12 % opacity).
pub const MESH_3D: RGBAColor = RGBAColor(0, 0, 0, 0.12);

/// Contour lines drawn over a heat map (white at 90 % opacity).
pub const CONTOUR: RGBAColor = RGBAColor(255, 255, 255, 0.9);

/// Opacity of the faces of a 3-D surface.
pub const SURFACE_FACE_OPACITY: f64 = 0.95;

/// Text sizes of one figure, px.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TextSizes {
    /// The figure's title.
    pub title: u32,
    /// Axis descriptions (and legend entries).
    pub axis: u32,
    /// Tick labels.
    pub tick: u32,
}

/// Text sizes of a closed-loop figure `width` px wide; `single` = one panel, not 2×3.
pub fn closed_loop_text(width: u32, single: bool) -> TextSizes {
    let (title, axis) = match (width >= 1200, single) {
        (true, true) => (34, 22),
        (true, false) => (30, 18),
        (false, _) => (20, 13),
    };
    TextSizes {
        title,
        axis,
        tick: axis - 2,
    }
}

/// Text sizes of the control-surface figure.
pub const SURFACE_TEXT: TextSizes = TextSizes {
    title: 26,
    axis: 20,
    tick: 14,
};

/// Text sizes of the convergence figure.
pub const CONVERGENCE_TEXT: TextSizes = TextSizes {
    title: 24,
    axis: 18,
    tick: 16,
};

/// Size of the control-surface figure (3-D surface, heat map, colour bar), px.
pub const SURFACE_SIZE: (u32, u32) = (1500, 640);

/// Size of the convergence figure, px.
pub const CONVERGENCE_SIZE: (u32, u32) = (1000, 640);

/// Anchors of the colour scale of surfaces (matplotlib's viridis: blue–green–yellow,
/// perceptually ordered).
const SCALE_ANCHORS: [(u8, u8, u8); 6] = [
    (68, 1, 84),
    (65, 68, 135),
    (42, 120, 142),
    (34, 168, 132),
    (122, 209, 81),
    (253, 231, 37),
];

/// The colour of `v` on the scale from `lo` to `hi` (clamped; the middle colour when the
/// range is empty).
pub fn scale_colour(v: f64, lo: f64, hi: f64) -> RGBColor {
    let t = if hi > lo {
        ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
    } else {
        0.5
    };
    let f = t * (SCALE_ANCHORS.len() - 1) as f64;
    let k = (f.floor() as usize).min(SCALE_ANCHORS.len() - 2);
    let u = f - k as f64;
    let mix = |a: u8, b: u8| (a as f64 + u * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (SCALE_ANCHORS[k], SCALE_ANCHORS[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Draws `mesh` in the figures' style: tick labels of `text.tick` (lowered by
/// [`text_drop`]), axis descriptions of `text.axis`, light and bold grid lines of
/// [`MESH_LIGHT`] and [`MESH_BOLD`]. What differs per chart (descriptions, label counts and
/// formats) is set on `mesh` before.
pub fn draw_mesh<X, Y, DB>(
    mesh: &mut MeshStyle<'_, '_, X, Y, DB>,
    text: TextSizes,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    X: Ranged + ValueFormatter<X::ValueType>,
    Y: Ranged + ValueFormatter<Y::ValueType>,
    DB: DrawingBackend,
{
    mesh.y_label_offset(text_drop(text.tick))
        .label_style((FONT, text.tick))
        .axis_desc_style((FONT, text.axis))
        .light_line_style(MESH_LIGHT)
        .bold_line_style(MESH_BOLD)
        .draw()
}

/// The builder of a single chart filling `area` under the caption `title` (of `text.title`):
/// a 16-px margin, 48 px below for the x labels and `y_label_area` px beside for the y labels.
pub fn captioned_chart<'a, 'b, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    text: TextSizes,
    y_label_area: u32,
) -> ChartBuilder<'a, 'b, DB> {
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(title, (FONT, text.title))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(y_label_area);
    builder
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_runs_through_its_anchors() {
        assert_eq!(scale_colour(0.0, 0.0, 5.0), RGBColor(68, 1, 84));
        assert_eq!(scale_colour(2.0, 0.0, 5.0), RGBColor(42, 120, 142));
        assert_eq!(scale_colour(5.0, 0.0, 5.0), RGBColor(253, 231, 37));
        // Halfway between anchors 0 and 1: (68+65)/2 = 66.5 → 67, (1+68)/2 = 34.5 → 35.
        assert_eq!(scale_colour(0.5, 0.0, 5.0), RGBColor(67, 35, 110));
        assert_eq!(scale_colour(-9.0, 0.0, 5.0), scale_colour(0.0, 0.0, 5.0));
        assert_eq!(scale_colour(1.0, 1.0, 1.0), scale_colour(2.5, 0.0, 5.0));
    }

    #[test]
    fn palette_repeats_and_text_shrinks_with_the_figure() {
        assert_eq!(series_colour(0), series_colour(8));
        assert_ne!(series_style(0), series_style(8));
        assert_eq!(closed_loop_text(1600, true).title, 34);
        assert_eq!(closed_loop_text(1600, false).tick, 16);
        assert_eq!(closed_loop_text(800, true).axis, 13);
    }
}
