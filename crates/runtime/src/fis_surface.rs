//! Control surfaces of fuzzy systems (the paper's Figs. 11–12): an N×N grid of one output over
//! two inputs, written as CSV (the `fis-vectors` layout: inputs, then outputs) and drawn as a
//! PNG with a 3-D surface beside a heat map with contour lines and a colour bar.

use crate::errors::RuntimeError;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use stewart_fuzzy::{Fis, FuzzyInferenceSystem};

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

/// A perceptually ordered blue–green–yellow colour scale (anchors of matplotlib's viridis).
fn scale_colour(v: f64, lo: f64, hi: f64) -> RGBColor {
    const ANCHORS: [(u8, u8, u8); 6] = [
        (68, 1, 84),
        (65, 68, 135),
        (42, 120, 142),
        (34, 168, 132),
        (122, 209, 81),
        (253, 231, 37),
    ];
    let t = if hi > lo {
        ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
    } else {
        0.5
    };
    let f = t * (ANCHORS.len() - 1) as f64;
    let k = (f.floor() as usize).min(ANCHORS.len() - 2);
    let u = f - k as f64;
    let mix = |a: u8, b: u8| (a as f64 + u * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (ANCHORS[k], ANCHORS[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

fn other(msg: impl Into<String>) -> RuntimeError {
    RuntimeError::Other(msg.into())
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

/// Samples output `output` over inputs `x` and `y` (an n×n grid over their ranges); the
/// other inputs are held at the midpoints of their ranges.
pub fn surface_grid(
    fis: &Fis,
    n: usize,
    x: usize,
    y: usize,
    output: usize,
) -> Result<SurfaceGrid, RuntimeError> {
    let ni = fis.num_inputs();
    if ni < 2 {
        return Err(other(format!(
            "a control surface needs two inputs; '{}' has {ni}",
            fis.name()
        )));
    }
    if x >= ni || y >= ni || x == y {
        return Err(other(format!(
            "surface inputs {x} and {y} must be two different inputs of 0..{ni}"
        )));
    }
    if output >= fis.num_outputs() {
        return Err(other(format!(
            "output {output} does not exist ('{}' has {})",
            fis.name(),
            fis.num_outputs()
        )));
    }
    if n < 2 {
        return Err(other("the grid needs at least 2 points per axis"));
    }
    let xs = grid_values(fis.input_range(x), n);
    let ys = grid_values(fis.input_range(y), n);
    let mut point: Vec<f64> = (0..ni)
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
                .map_err(|e| other(format!("evaluating '{}': {e}", fis.name())))?;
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

/// Contour segments of `grid` at `level` by marching squares (in data coordinates).
fn contour_segments(grid: &SurfaceGrid, level: f64) -> Vec<[(f64, f64); 2]> {
    let mut segs = Vec::new();
    let (xs, ys, z) = (&grid.xs, &grid.ys, &grid.z);
    let lerp = |a: (f64, f64, f64), b: (f64, f64, f64)| {
        let t = (level - a.2) / (b.2 - a.2);
        (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
    };
    for iy in 0..ys.len() - 1 {
        for ix in 0..xs.len() - 1 {
            let c = [
                (xs[ix], ys[iy], z[iy][ix]),
                (xs[ix + 1], ys[iy], z[iy][ix + 1]),
                (xs[ix + 1], ys[iy + 1], z[iy + 1][ix + 1]),
                (xs[ix], ys[iy + 1], z[iy + 1][ix]),
            ];
            let mut cross = Vec::with_capacity(4);
            for k in 0..4 {
                let (a, b) = (c[k], c[(k + 1) % 4]);
                if (a.2 < level) != (b.2 < level) {
                    cross.push(lerp(a, b));
                }
            }
            if cross.len() == 2 {
                segs.push([cross[0], cross[1]]);
            } else if cross.len() == 4 {
                segs.push([cross[0], cross[1]]);
                segs.push([cross[2], cross[3]]);
            }
        }
    }
    segs
}

fn draw_err<E: std::fmt::Debug>(e: E) -> RuntimeError {
    other(format!("drawing the surface: {e:?}"))
}

/// Draws the grid as a PNG: a 3-D surface (left) and a heat map with contours and a colour bar.
pub fn plot_surface_png(grid: &SurfaceGrid, title: &str, path: &Path) -> Result<(), RuntimeError> {
    let root = BitMapBackend::new(path, (1500, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err)?;
    let root = root.titled(title, ("sans-serif", 26)).map_err(draw_err)?;
    let (left, right) = root.split_horizontally(760);
    let (heat, bar) = right.split_horizontally(620);
    let (zmin, zmax) = grid.z_range;
    let colour = |v: f64| scale_colour(v, zmin, zmax);
    let (x0, x1) = (grid.xs[0], *grid.xs.last().expect("n >= 2"));
    let (y0, y1) = (grid.ys[0], *grid.ys.last().expect("n >= 2"));
    let n = grid.xs.len();
    let index =
        |v: f64, lo: f64, hi: f64| (((v - lo) / (hi - lo)) * (n - 1) as f64).round() as usize;

    // 3-D surface: x = first input, vertical = output, depth = second input.
    let mut chart = ChartBuilder::on(&left)
        .margin(20)
        .build_cartesian_3d(x0..x1, zmin..zmax, y0..y1)
        .map_err(draw_err)?;
    chart.with_projection(|mut p| {
        p.pitch = 0.45;
        p.yaw = 0.65;
        p.scale = 0.8;
        p.into_matrix()
    });
    chart
        .configure_axes()
        .light_grid_style(BLACK.mix(0.12))
        .max_light_lines(4)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(draw_err)?;
    let style = |v: &f64| colour(*v).mix(0.95).filled();
    chart
        .draw_series(
            SurfaceSeries::xoz(grid.xs.iter().copied(), grid.ys.iter().copied(), |x, y| {
                grid.z[index(y, y0, y1).min(n - 1)][index(x, x0, x1).min(n - 1)]
            })
            .style_func(&style),
        )
        .map_err(draw_err)?;
    let label = ("sans-serif", 20).into_font().color(&BLACK);
    chart
        .draw_series([
            // The x edge runs along the front-left at depth y1, the depth edge along the
            // front-right at x = x1 (see the projection above).
            Text::new(
                grid.x_name.clone(),
                (0.5 * (x0 + x1), zmin, y1 + 0.3 * (y1 - y0)),
                label.clone(),
            ),
            Text::new(
                grid.y_name.clone(),
                (x1 + 0.3 * (x1 - x0), zmin, 0.5 * (y0 + y1)),
                label.clone(),
            ),
            Text::new(
                grid.z_name.clone(),
                (x0, zmax + 0.12 * (zmax - zmin), y1),
                label.clone(),
            ),
        ])
        .map_err(draw_err)?;

    // Heat map with contour lines.
    let mut hm = ChartBuilder::on(&heat)
        .margin(20)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(draw_err)?;
    hm.configure_mesh()
        .disable_mesh()
        .x_desc(grid.x_name.as_str())
        .y_desc(grid.y_name.as_str())
        .axis_desc_style(("sans-serif", 20))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(draw_err)?;
    let hx = (x1 - x0) / (n - 1) as f64 / 2.0;
    let hy = (y1 - y0) / (grid.ys.len() - 1) as f64 / 2.0;
    hm.draw_series(grid.ys.iter().enumerate().flat_map(|(iy, &vy)| {
        grid.xs.iter().enumerate().map(move |(ix, &vx)| {
            let v = grid.z[iy][ix];
            Rectangle::new(
                [
                    ((vx - hx).max(x0), (vy - hy).max(y0)),
                    ((vx + hx).min(x1), (vy + hy).min(y1)),
                ],
                colour(v).filled(),
            )
        })
    }))
    .map_err(draw_err)?;
    let levels = 8;
    for k in 1..levels {
        let level = zmin + (zmax - zmin) * k as f64 / levels as f64;
        hm.draw_series(
            contour_segments(grid, level)
                .into_iter()
                .map(|s| PathElement::new(s.to_vec(), WHITE.mix(0.9).stroke_width(1))),
        )
        .map_err(draw_err)?;
    }

    // Colour bar.
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(20)
        .margin_bottom(65)
        .margin_right(10)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, zmin..zmax)
        .map_err(draw_err)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(grid.z_name.as_str())
        .axis_desc_style(("sans-serif", 20))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(draw_err)?;
    let steps = 200;
    cb.draw_series((0..steps).map(|k| {
        let a = zmin + (zmax - zmin) * k as f64 / steps as f64;
        let b = zmin + (zmax - zmin) * (k + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], colour(0.5 * (a + b)).filled())
    }))
    .map_err(draw_err)?;
    root.present().map_err(draw_err)?;
    Ok(())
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
/// `DIR/surface_<output>.csv` and `.png`.
pub fn write_surface(fis: &Fis, n: usize, dir: &Path) -> Result<Vec<SurfaceFiles>, RuntimeError> {
    std::fs::create_dir_all(dir).map_err(|source| RuntimeError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut files = Vec::new();
    for j in 0..fis.num_outputs() {
        let grid = surface_grid(fis, n, 0, 1, j)?;
        let stem = format!("surface_{}", grid.z_name);
        let csv = dir.join(format!("{stem}.csv"));
        std::fs::write(&csv, grid.to_csv()).map_err(|source| RuntimeError::Io {
            path: csv.clone(),
            source,
        })?;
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
    fn contours_cross_cells_where_the_level_lies_between_corners() {
        let grid = SurfaceGrid {
            x_name: "x".into(),
            y_name: "y".into(),
            z_name: "z".into(),
            xs: vec![0.0, 1.0],
            ys: vec![0.0, 1.0],
            z: vec![vec![0.0, 1.0], vec![0.0, 1.0]],
            z_range: (0.0, 1.0),
        };
        let segs = contour_segments(&grid, 0.25);
        assert_eq!(segs.len(), 1);
        for p in segs[0] {
            assert!((p.0 - 0.25).abs() < 1e-15);
        }
    }
}
