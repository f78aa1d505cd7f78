//! Control surfaces of fuzzy systems (the paper's Figs. 11–12): an N×N grid of one output
//! over two inputs, written as CSV (the `fis-vectors` layout: inputs, then outputs) and drawn
//! as a PNG with a 3-D surface beside a heat map with contour lines and a colour bar.

mod draw;

use std::path::{Path, PathBuf};

use stewart_fuzzy::{Fis, FuzzyInferenceSystem};

use crate::FigureError;
pub use draw::plot_surface_png;

/// Most grid points per axis: a 1001×1001 grid is a million evaluations and cells to draw.
pub const MAX_GRID_POINTS: usize = 1001;

/// Grid points per axis of the surfaces written beside a tuning's results.
pub const TUNED_SURFACE_POINTS: usize = 41;

/// One output of a fuzzy system sampled on a grid over two of its inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceGrid {
    /// Name of the input along x.
    pub x_name: String,
    /// Name of the input along y.
    pub y_name: String,
    /// Name of the output.
    pub z_name: String,
    /// Grid values of the x input (its range, evenly spaced).
    pub xs: Vec<f64>,
    /// Grid values of the y input.
    pub ys: Vec<f64>,
    /// `z[iy][ix]`: the output at (xs[ix], ys[iy]).
    pub z: Vec<Vec<f64>>,
    /// Range of the output variable.
    pub z_range: (f64, f64),
}

fn grid_values(range: (f64, f64), n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            if k + 1 == n {
                range.1
            } else {
                range.0 + (range.1 - range.0) * k as f64 / (n - 1) as f64
            }
        })
        .collect()
}

/// Checks the inputs, output and grid size of a surface of `fis`.
fn check_surface(
    fis: &Fis,
    n: usize,
    x: usize,
    y: usize,
    output: usize,
) -> Result<(), FigureError> {
    let bad = |reason: String| {
        Err(FigureError::Surface {
            fis: fis.name().to_string(),
            reason,
        })
    };
    let ni = fis.num_inputs();
    if ni < 2 {
        return bad(format!("a control surface needs two inputs; it has {ni}"));
    }
    if x >= ni || y >= ni || x == y {
        return bad(format!(
            "surface inputs {x} and {y} must be two different inputs of 0..{ni}"
        ));
    }
    if output >= fis.num_outputs() {
        return bad(format!(
            "output {output} does not exist (it has {})",
            fis.num_outputs()
        ));
    }
    if !(2..=MAX_GRID_POINTS).contains(&n) {
        return bad(format!(
            "the grid needs 2..={MAX_GRID_POINTS} points per axis, got {n}"
        ));
    }
    for (what, (lo, hi)) in [
        ("input x", fis.input_range(x)),
        ("input y", fis.input_range(y)),
        ("output", fis.output_range(output)),
    ] {
        if !(hi - lo).is_finite() || hi <= lo {
            return bad(format!(
                "the {what} range [{lo:?}, {hi:?}] has no finite width"
            ));
        }
    }
    Ok(())
}

/// Samples output `output` over inputs `x` and `y` (an n×n grid over their ranges, n in
/// 2..=[`MAX_GRID_POINTS`]); the other inputs are held at the midpoints of their ranges.
/// A non-finite output value is an error.
pub fn surface_grid(
    fis: &Fis,
    n: usize,
    x: usize,
    y: usize,
    output: usize,
) -> Result<SurfaceGrid, FigureError> {
    check_surface(fis, n, x, y, output)?;
    let fail = |reason: String| FigureError::Surface {
        fis: fis.name().to_string(),
        reason,
    };
    let xs = grid_values(fis.input_range(x), n);
    let ys = grid_values(fis.input_range(y), n);
    let mut point: Vec<f64> = (0..fis.num_inputs())
        .map(|i| {
            let (lo, hi) = fis.input_range(i);
            0.5 * (lo + hi)
        })
        .collect();
    let mut scratch = fis.new_scratch();
    let mut out = vec![0.0; fis.num_outputs()];
    let mut z = Vec::with_capacity(n);
    for &vy in &ys {
        let mut row = Vec::with_capacity(n);
        for &vx in &xs {
            point[x] = vx;
            point[y] = vy;
            fis.evaluate_into(&point, &mut out, &mut scratch)
                .map_err(|e| fail(format!("evaluating at ({vx}, {vy}): {e}")))?;
            if !out[output].is_finite() {
                return Err(fail(format!(
                    "the output is {} at ({vx}, {vy})",
                    out[output]
                )));
            }
            row.push(out[output]);
        }
        z.push(row);
    }
    let names = fis.input_names();
    Ok(SurfaceGrid {
        x_name: names[x].to_string(),
        y_name: names[y].to_string(),
        z_name: fis.output_names()[output].to_string(),
        xs,
        ys,
        z,
        z_range: fis.output_range(output),
    })
}

impl SurfaceGrid {
    /// The grid as CSV: header `x_name,y_name,z_name`, one row per point (x varies slowest,
    /// like the reference vectors), numbers in round-trip precision.
    pub fn to_csv(&self) -> String {
        let mut s = format!("{},{},{}\n", self.x_name, self.y_name, self.z_name);
        for (ix, &vx) in self.xs.iter().enumerate() {
            for (iy, &vy) in self.ys.iter().enumerate() {
                s.push_str(&format!("{vx:?},{vy:?},{:?}\n", self.z[iy][ix]));
            }
        }
        s
    }

    /// Smallest and largest value on the grid.
    pub fn z_extent(&self) -> (f64, f64) {
        self.z
            .iter()
            .flatten()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            })
    }
}

/// The files written by [`write_surface`].
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceFiles {
    /// The grid as CSV.
    pub csv: PathBuf,
    /// The picture.
    pub png: PathBuf,
}

/// Samples every output of `fis` over inputs 0 and 1 on an n×n grid and writes
/// `DIR/surface_<output>.csv` and `.png` (DIR is created if needed).
pub fn write_surface(fis: &Fis, n: usize, dir: &Path) -> Result<Vec<SurfaceFiles>, FigureError> {
    std::fs::create_dir_all(dir).map_err(|e| FigureError::io(dir, e))?;
    let mut files = Vec::new();
    for j in 0..fis.num_outputs() {
        let grid = surface_grid(fis, n, 0, 1, j)?;
        let stem = format!("surface_{}", grid.z_name);
        let csv = dir.join(format!("{stem}.csv"));
        std::fs::write(&csv, grid.to_csv()).map_err(|e| FigureError::io(&csv, e))?;
        let png = dir.join(format!("{stem}.png"));
        let title = format!(
            "{}: {} over ({}, {})",
            fis.name(),
            grid.z_name,
            grid.x_name,
            grid.y_name
        );
        plot_surface_png(&grid, &title, &png)?;
        files.push(SurfaceFiles { csv, png });
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use stewart_fuzzy::paper;

    #[test]
    fn grid_matches_direct_evaluation_and_csv_layout() {
        let g = paper::gamma_system(paper::GAMMA_RANGE, &paper::GAMMA_TABLE).unwrap();
        let grid = surface_grid(&g, 5, 0, 1, 0).unwrap();
        assert_eq!(grid.xs, vec![-1.0, -0.5, 0.0, 0.5, 1.0]);
        assert_eq!(grid.z[3][1], g.evaluate(&[-0.5, 0.5]).unwrap()[0]);
        let csv = grid.to_csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "e,e_dot,gamma");
        assert_eq!(lines.len(), 26);
        assert!(lines[2].starts_with("-1.0,-0.5,"));
        assert!(surface_grid(&g, 1, 0, 1, 0).is_err());
        assert!(surface_grid(&g, 5, 0, 0, 0).is_err());
    }

    #[test]
    fn bad_surfaces_are_refused_before_sampling() {
        let g = paper::gamma_system(paper::GAMMA_RANGE, &paper::GAMMA_TABLE).unwrap();
        for (n, x, y, output, expected) in [
            (1, 0, 1, 0, "2..=1001 points per axis, got 1"),
            (MAX_GRID_POINTS + 1, 0, 1, 0, "got 1002"),
            (5, 0, 0, 0, "two different inputs"),
            (5, 0, 2, 0, "two different inputs"),
            (5, 0, 1, 1, "output 1 does not exist"),
        ] {
            let e = surface_grid(&g, n, x, y, output).unwrap_err().to_string();
            assert!(e.contains(expected), "{e}");
            assert!(e.contains(g.name()), "{e}");
        }
    }
}
