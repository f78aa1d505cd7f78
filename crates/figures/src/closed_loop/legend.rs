//! The legend of a closed-loop figure: one entry per run, then the reference and the
//! force-limit entries where the figure has them, centred in lines that wrap at the figure
//! width.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::style::{FONT, SeriesStyle, text_drop};

/// Legend geometry, px: line sample length, sample-to-text gap, entry spacing.
const LEGEND_SAMPLE: i32 = 52;
const LEGEND_GAP: i32 = 8;
const LEGEND_SPACING: i32 = 32;

/// Width of the line samples, px.
const SAMPLE_WIDTH: u32 = 2;

/// A figure's legend, laid out in centred lines that wrap at the figure width.
pub(super) struct Legend<'a> {
    /// (label, look, width of the label in px).
    entries: Vec<(String, SeriesStyle, i32)>,
    /// Entry indices per line.
    lines: Vec<Vec<usize>>,
    style: TextStyle<'a>,
    line_height: u32,
    /// See [`text_drop`].
    drop: i32,
}

impl<'a> Legend<'a> {
    /// Lays out `labels` (text and line look) in text of `text_px` px for `area`'s width.
    pub(super) fn new<DB: DrawingBackend>(
        area: &DrawingArea<DB, Shift>,
        labels: Vec<(String, SeriesStyle)>,
        text_px: u32,
    ) -> Result<Self, DrawingAreaErrorKind<DB::ErrorType>> {
        let style =
            TextStyle::from((FONT, text_px).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
        let mut entries = Vec::with_capacity(labels.len());
        for (label, look) in labels {
            let (w, _) = area.estimate_text_size(&label, &style)?;
            entries.push((label, look, w as i32));
        }
        let available = area.dim_in_pixel().0 as i32 - 40;
        let mut lines: Vec<Vec<usize>> = Vec::new();
        let mut used = 0;
        for (k, (_, _, w)) in entries.iter().enumerate() {
            let width = LEGEND_SAMPLE + LEGEND_GAP + w;
            match lines.last_mut() {
                Some(line) if used + LEGEND_SPACING + width <= available => {
                    line.push(k);
                    used += LEGEND_SPACING + width;
                }
                _ => {
                    lines.push(vec![k]);
                    used = width;
                }
            }
        }
        Ok(Self {
            entries,
            lines,
            style,
            line_height: text_px * 3 / 2 + 4,
            drop: text_drop(text_px),
        })
    }

    /// Height the legend needs, px.
    pub(super) fn height(&self) -> u32 {
        self.line_height * self.lines.len().max(1) as u32 + 8
    }

    /// Draws the legend centred in `area`.
    pub(super) fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let width = area.dim_in_pixel().0 as i32;
        for (row, line) in self.lines.iter().enumerate() {
            let total: i32 = line
                .iter()
                .map(|&k| LEGEND_SAMPLE + LEGEND_GAP + self.entries[k].2)
                .sum::<i32>()
                + LEGEND_SPACING * (line.len() as i32 - 1);
            let mut x = ((width - total) / 2).max(4);
            let y = 4 + (self.line_height * row as u32 + self.line_height / 2) as i32;
            for &k in line {
                let (label, look, w) = &self.entries[k];
                let end = x + LEGEND_SAMPLE;
                let stroke = look.colour.stroke_width(SAMPLE_WIDTH);
                // The dash lengths of a 1-px line, so that a sample shows a few of them.
                match look.dash.pattern(1) {
                    None => area.draw(&PathElement::new(vec![(x, y), (end, y)], stroke))?,
                    Some((on, off)) => area.draw(&DashedPathElement::new(
                        vec![(x, y), (end, y)],
                        on,
                        off,
                        stroke,
                    ))?,
                }
                area.draw(&Text::new(
                    label.clone(),
                    (end + LEGEND_GAP, y + self.drop),
                    self.style.clone(),
                ))?;
                x = end + LEGEND_GAP + w + LEGEND_SPACING;
            }
        }
        Ok(())
    }
}
