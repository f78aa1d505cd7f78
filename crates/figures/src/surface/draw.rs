//! Drawing a control surface, one function per part: the layout, the 3-D projection and
//! axes, the surface's faces, the axis names, the heat map with its contours and the
//! colour bar.

use plotters::coord::Shift;
use plotters::coord::cartesian::{Cartesian2d, Cartesian3d};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;

use super::SurfaceGrid;
use crate::FigureError;
use crate::style::{
    BACKGROUND, CONTOUR, FONT, MESH_3D, SURFACE_FACE_OPACITY, SURFACE_SIZE, SURFACE_TEXT, TEXT,
    scale_colour, titled, use_bundled_font,
};

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type Chart3d<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian3d<RangedCoordf64, RangedCoordf64, RangedCoordf64>,
>;
/// A drawing error of the bitmap backend.
type DrawError = DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>;
type Chart2d<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Width of the 3-D surface's part of the figure, px.
const SURFACE_WIDTH: u32 = 760;
/// Width of the heat map's part (the colour bar takes the rest), px.
const HEAT_MAP_WIDTH: u32 = 620;
/// Contour levels: the output range cut into this many equal parts.
const CONTOUR_PARTS: usize = 8;
/// Bands of the colour bar.
const COLOUR_BAR_BANDS: usize = 200;

/// The extent of a grid: inputs x and y, and the output range z.
#[derive(Clone, Copy)]
struct Bounds {
    x: (f64, f64),
    y: (f64, f64),
    z: (f64, f64),
}

impl Bounds {
    fn of(grid: &SurfaceGrid) -> Self {
        let last = |v: &[f64]| v[v.len() - 1];
        Self {
            x: (grid.xs[0], last(&grid.xs)),
            y: (grid.ys[0], last(&grid.ys)),
            z: grid.z_range,
        }
    }

    fn colour(&self, v: f64) -> RGBColor {
        scale_colour(v, self.z.0, self.z.1)
    }
}

/// Draws the grid as a PNG: a 3-D surface (left) and a heat map with contours and a colour
/// bar (right). The grid is checked first: at least 2 points per axis, and finite ranges.
pub fn plot_surface_png(grid: &SurfaceGrid, title: &str, path: &Path) -> Result<(), FigureError> {
    check_grid(grid)?;
    use_bundled_font(path)?;
    let err = |e: DrawingAreaErrorKind<_>| FigureError::drawing(path, e);
    let root = BitMapBackend::new(path, SURFACE_SIZE).into_drawing_area();
    root.fill(&BACKGROUND).map_err(err)?;
    let root = titled(&root, title, SURFACE_TEXT.title).map_err(err)?;
    let (left, right) = root.split_horizontally(SURFACE_WIDTH);
    let (heat, bar) = right.split_horizontally(HEAT_MAP_WIDTH);
    let bounds = Bounds::of(grid);
    draw_surface_3d(&left, grid, bounds, path)?;
    draw_heat_map(&heat, grid, bounds, path)?;
    draw_colour_bar(&bar, grid, bounds, path)?;
    root.present().map_err(err)
}

/// Refuses grids that cannot be drawn: fewer than 2 points per axis, a ragged `z`, or a
/// range without finite positive width.
fn check_grid(grid: &SurfaceGrid) -> Result<(), FigureError> {
    let bad = |reason: String| {
        Err(FigureError::Surface {
            fis: grid.z_name.clone(),
            reason,
        })
    };
    let (nx, ny) = (grid.xs.len(), grid.ys.len());
    if nx < 2 || ny < 2 {
        return bad(format!(
            "the grid needs at least 2 points per axis, got {nx}×{ny}"
        ));
    }
    if grid.z.len() != ny || grid.z.iter().any(|row| row.len() != nx) {
        return bad(format!("the values are not a {ny}×{nx} table"));
    }
    let b = Bounds::of(grid);
    for (what, (lo, hi)) in [
        (&grid.x_name, b.x),
        (&grid.y_name, b.y),
        (&grid.z_name, b.z),
    ] {
        if !((hi - lo).is_finite() && hi > lo) {
            return bad(format!(
                "the range of {what}, [{lo:?}, {hi:?}], has no finite width"
            ));
        }
    }
    Ok(())
}

/// The 3-D view: x = first input, vertical = output, depth = second input.
fn draw_surface_3d(
    area: &Area<'_>,
    grid: &SurfaceGrid,
    b: Bounds,
    path: &Path,
) -> Result<(), FigureError> {
    let err = |e: DrawingAreaErrorKind<_>| FigureError::drawing(path, e);
    let mut chart = ChartBuilder::on(area)
        .margin(20)
        .build_cartesian_3d(b.x.0..b.x.1, b.z.0..b.z.1, b.y.0..b.y.1)
        .map_err(err)?;
    chart.with_projection(|mut p| {
        p.pitch = 0.45;
        p.yaw = 0.65;
        p.scale = 0.8;
        p.into_matrix()
    });
    chart
        .configure_axes()
        .light_grid_style(MESH_3D)
        .max_light_lines(4)
        .label_style((FONT, SURFACE_TEXT.tick))
        .draw()
        .map_err(err)?;
    draw_faces(&mut chart, grid, b).map_err(err)?;
    draw_axis_names(&mut chart, grid, b).map_err(err)
}

/// The surface's faces, coloured by the output scale.
fn draw_faces(chart: &mut Chart3d<'_, '_>, grid: &SurfaceGrid, b: Bounds) -> Result<(), DrawError> {
    let n = grid.xs.len();
    let index = |v: f64, (lo, hi): (f64, f64)| {
        ((((v - lo) / (hi - lo)) * (n - 1) as f64).round() as usize).min(n - 1)
    };
    let style = |v: &f64| b.colour(*v).mix(SURFACE_FACE_OPACITY).filled();
    chart.draw_series(
        SurfaceSeries::xoz(grid.xs.iter().copied(), grid.ys.iter().copied(), |x, y| {
            grid.z[index(y, b.y)][index(x, b.x)]
        })
        .style_func(&style),
    )?;
    Ok(())
}

/// The names of the inputs and the output beside the 3-D axes.
fn draw_axis_names(
    chart: &mut Chart3d<'_, '_>,
    grid: &SurfaceGrid,
    b: Bounds,
) -> Result<(), DrawError> {
    let label = (FONT, SURFACE_TEXT.axis).into_font().color(&TEXT);
    let ((x0, x1), (y0, y1), (zmin, zmax)) = (b.x, b.y, b.z);
    chart.draw_series([
        // The x edge runs along the front-left at depth y1, the depth edge along the
        // front-right at x = x1 (see the projection of `draw_surface_3d`).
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
    ])?;
    Ok(())
}

/// The heat map over the two inputs, with its axes and contour lines.
fn draw_heat_map(
    area: &Area<'_>,
    grid: &SurfaceGrid,
    b: Bounds,
    path: &Path,
) -> Result<(), FigureError> {
    let err = |e: DrawingAreaErrorKind<_>| FigureError::drawing(path, e);
    let mut chart = ChartBuilder::on(area)
        .margin(20)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(b.x.0..b.x.1, b.y.0..b.y.1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(grid.x_name.as_str())
        .y_desc(grid.y_name.as_str())
        .axis_desc_style((FONT, SURFACE_TEXT.axis))
        .label_style((FONT, SURFACE_TEXT.tick))
        .draw()
        .map_err(err)?;
    draw_cells(&mut chart, grid, b).map_err(err)?;
    draw_contours(&mut chart, grid, b).map_err(err)
}

/// One rectangle per grid point, centred on it and clipped to the ranges.
fn draw_cells(chart: &mut Chart2d<'_, '_>, grid: &SurfaceGrid, b: Bounds) -> Result<(), DrawError> {
    let ((x0, x1), (y0, y1)) = (b.x, b.y);
    let hx = (x1 - x0) / (grid.xs.len() - 1) as f64 / 2.0;
    let hy = (y1 - y0) / (grid.ys.len() - 1) as f64 / 2.0;
    chart.draw_series(grid.ys.iter().enumerate().flat_map(|(iy, &vy)| {
        grid.xs.iter().enumerate().map(move |(ix, &vx)| {
            Rectangle::new(
                [
                    ((vx - hx).max(x0), (vy - hy).max(y0)),
                    ((vx + hx).min(x1), (vy + hy).min(y1)),
                ],
                b.colour(grid.z[iy][ix]).filled(),
            )
        })
    }))?;
    Ok(())
}

/// Contour lines at the inner levels of the output range.
fn draw_contours(
    chart: &mut Chart2d<'_, '_>,
    grid: &SurfaceGrid,
    b: Bounds,
) -> Result<(), DrawError> {
    let (zmin, zmax) = b.z;
    for k in 1..CONTOUR_PARTS {
        let level = zmin + (zmax - zmin) * k as f64 / CONTOUR_PARTS as f64;
        chart.draw_series(
            contour_segments(grid, level)
                .into_iter()
                .map(|s| PathElement::new(s.to_vec(), CONTOUR.stroke_width(1))),
        )?;
    }
    Ok(())
}

/// The colour bar of the output range, with the output's name.
fn draw_colour_bar(
    area: &Area<'_>,
    grid: &SurfaceGrid,
    b: Bounds,
    path: &Path,
) -> Result<(), FigureError> {
    let err = |e: DrawingAreaErrorKind<_>| FigureError::drawing(path, e);
    let (zmin, zmax) = b.z;
    let mut chart = ChartBuilder::on(area)
        .margin_top(20)
        .margin_bottom(65)
        .margin_right(10)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, zmin..zmax)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(grid.z_name.as_str())
        .axis_desc_style((FONT, SURFACE_TEXT.axis))
        .label_style((FONT, SURFACE_TEXT.tick))
        .draw()
        .map_err(err)?;
    let band = |k: usize| zmin + (zmax - zmin) * k as f64 / COLOUR_BAR_BANDS as f64;
    chart
        .draw_series((0..COLOUR_BAR_BANDS).map(|k| {
            let (lo, hi) = (band(k), band(k + 1));
            Rectangle::new([(0.0, lo), (1.0, hi)], b.colour(0.5 * (lo + hi)).filled())
        }))
        .map_err(err)?;
    Ok(())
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

#[cfg(test)]
mod tests {
    use super::*;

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
