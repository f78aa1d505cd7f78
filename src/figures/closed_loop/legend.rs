//! The legend of a closed-loop figure: one entry per run plus the dashed force-limit
//! entry, centred in lines that wrap at the figure width.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::Figure;
use crate::figures::style::{FONT, LIMIT_COLOUR};

/// Legend geometry, px: line sample length, sample-to-text gap, entry spacing.
const LEGEND_SAMPLE: i32 = 34;
const LEGEND_GAP: i32 = 8;
const LEGEND_SPACING: i32 = 32;

/// A figure's legend: one entry per curve plus the dashed force-limit entry, laid out in
/// centred lines that wrap at the figure width.
pub(super) struct Legend<'a> {
    /// (label, colour; `None` = the dashed limit line, width of the label in px).
    entries: Vec<(String, Option<RGBColor>, i32)>,
    /// Entry indices per line.
    lines: Vec<Vec<usize>>,
    style: TextStyle<'a>,
    line_height: u32,
}

impl<'a> Legend<'a> {
    pub(super) fn new<DB: DrawingBackend>(
        area: &DrawingArea<DB, Shift>,
        figure: &Figure<'_>,
        limit: Option<f64>,
        text_px: u32,
    ) -> Result<Self, DrawingAreaErrorKind<DB::ErrorType>> {
        let style =
            TextStyle::from((FONT, text_px).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
        let mut labels: Vec<(String, Option<RGBColor>)> = figure
            .curves
            .iter()
            .map(|c| (c.name.to_string(), Some(c.colour)))
            .collect();
        if let Some(l) = limit {
            labels.push((format!("±{l} N force limit"), None));
        }
        let mut entries = Vec::with_capacity(labels.len());
        for (label, colour) in labels {
            let (w, _) = area.estimate_text_size(&label, &style)?;
            entries.push((label, colour, w as i32));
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
                let (label, colour, w) = &self.entries[k];
                let end = x + LEGEND_SAMPLE;
                match colour {
                    Some(c) => {
                        area.draw(&PathElement::new(vec![(x, y), (end, y)], c.stroke_width(3)))?
                    }
                    None => {
                        for dash in (x..end).step_by(13) {
                            area.draw(&PathElement::new(
                                vec![(dash, y), ((dash + 8).min(end), y)],
                                LIMIT_COLOUR.stroke_width(1),
                            ))?;
                        }
                    }
                }
                area.draw(&Text::new(
                    label.clone(),
                    (end + LEGEND_GAP, y),
                    self.style.clone(),
                ))?;
                x = end + LEGEND_GAP + w + LEGEND_SPACING;
            }
        }
        Ok(())
    }
}
