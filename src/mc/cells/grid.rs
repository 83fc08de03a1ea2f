//! The cells of a map: equal-area rings (radii R·√(i/rings)), sectors of
//! 360°/sectors counter-clockwise from the +x axis, and layers of equal
//! height between z_min and z_max of the working cylinder.

use crate::study::Study;

/// Most rings, sectors or layers of a map.
pub const MAX_DIVISIONS: u32 = 64;
/// Most cells of a map (each holds a histogram per response).
pub const MAX_CELLS: u32 = 4096;

/// An axis of the cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    Rings,
    Sectors,
    Layers,
}

impl Axis {
    pub fn name(self) -> &'static str {
        match self {
            Axis::Rings => "rings",
            Axis::Sectors => "sectors",
            Axis::Layers => "layers",
        }
    }
}

/// How the working cylinder is cut into cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MapSpec {
    /// Equal-area rings.
    pub rings: u32,
    /// Angular sectors, counter-clockwise from +x.
    pub sectors: u32,
    /// Layers of equal height.
    pub layers: u32,
}

impl Default for MapSpec {
    fn default() -> MapSpec {
        MapSpec {
            rings: 4,
            sectors: 12,
            layers: 4,
        }
    }
}

/// A cut the map refuses.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum MapSpecError {
    #[error("{} = {value}: must be from 1 to {MAX_DIVISIONS}", .axis.name())]
    Divisions { axis: Axis, value: u32 },
    #[error(
        "{rings} rings × {sectors} sectors × {layers} layers = {cells} cells: at most {MAX_CELLS}"
    )]
    TooManyCells {
        rings: u32,
        sectors: u32,
        layers: u32,
        cells: u64,
    },
}

impl MapSpec {
    /// The number of cells.
    pub fn cells(&self) -> usize {
        self.rings as usize * self.sectors as usize * self.layers as usize
    }

    /// Every axis in 1..=[`MAX_DIVISIONS`], at most [`MAX_CELLS`] cells.
    pub fn validate(&self) -> Result<(), MapSpecError> {
        for (axis, value) in [
            (Axis::Rings, self.rings),
            (Axis::Sectors, self.sectors),
            (Axis::Layers, self.layers),
        ] {
            if !(1..=MAX_DIVISIONS).contains(&value) {
                return Err(MapSpecError::Divisions { axis, value });
            }
        }
        let cells = u64::from(self.rings) * u64::from(self.sectors) * u64::from(self.layers);
        if cells > u64::from(MAX_CELLS) {
            return Err(MapSpecError::TooManyCells {
                rings: self.rings,
                sectors: self.sectors,
                layers: self.layers,
                cells,
            });
        }
        Ok(())
    }
}

impl MapSpec {
    /// The cell beside `cell` on the top view (x to the right, y up), in
    /// the direction (`dx`, `dy`): the first cell of another column met
    /// walking from `cell`'s centre that way, in the same layer. `cell`
    /// itself where the walk leaves the cylinder first. So the arrow keys
    /// move the cursor on the screen, whatever the angle.
    pub fn beside(self, cell: Cell, dx: i8, dy: i8) -> Cell {
        let unit = Grid {
            spec: self,
            radius_mm: 1.0,
            z_min_mm: 0.0,
            z_max_mm: 1.0,
        };
        let r = ((f64::from(cell.ring) + 0.5) / f64::from(self.rings.max(1))).sqrt();
        let t =
            (f64::from(cell.sector) + 0.5) * std::f64::consts::TAU / f64::from(self.sectors.max(1));
        let (mut x, mut y) = (r * t.cos(), r * t.sin());
        // steps far finer than the narrowest cell (the inner ring's sectors
        // at 64 sectors are ~0.1 wide at its centre)
        const STEP: f64 = 1.0 / 1024.0;
        for _ in 0..4096 {
            x += f64::from(dx) * STEP;
            y += f64::from(dy) * STEP;
            let rho = x.hypot(y);
            if rho > 1.0 {
                break;
            }
            let (ring, sector) = (unit.ring_of(rho), unit.sector_of(y.atan2(x)));
            if (ring, sector) != (cell.ring, cell.sector) {
                return Cell {
                    ring,
                    sector,
                    layer: cell.layer,
                };
            }
        }
        cell
    }
}

/// One cell: ring (from the centre out), sector (counter-clockwise from
/// +x) and layer (from z_min up), all 0-based.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Cell {
    pub ring: u32,
    pub sector: u32,
    pub layer: u32,
}

/// The cells of a working cylinder: where a position falls and each
/// cell's bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub spec: MapSpec,
    pub radius_mm: f64,
    pub z_min_mm: f64,
    pub z_max_mm: f64,
}

impl Grid {
    pub fn of(study: &Study, spec: MapSpec) -> Grid {
        let w = &study.workspace;
        Grid {
            spec,
            radius_mm: w.radius_mm,
            z_min_mm: w.z_min_mm,
            z_max_mm: w.z_max_mm,
        }
    }

    pub fn cells(&self) -> usize {
        self.spec.cells()
    }

    /// The flat index of a cell: ring-major, then sector, then layer.
    pub fn index(&self, cell: Cell) -> usize {
        let s = &self.spec;
        ((cell.ring as usize * s.sectors as usize) + cell.sector as usize) * s.layers as usize
            + cell.layer as usize
    }

    /// The cell of a flat index.
    pub fn cell(&self, index: usize) -> Cell {
        let s = &self.spec;
        let layers = s.layers as usize;
        let sectors = s.sectors as usize;
        Cell {
            ring: (index / layers / sectors) as u32,
            sector: (index / layers % sectors) as u32,
            layer: (index % layers) as u32,
        }
    }

    /// The ring of radius `r_mm` (a radius beyond the cylinder's is in the
    /// outer ring).
    pub fn ring_of(&self, r_mm: f64) -> u32 {
        let f = if self.radius_mm > 0.0 {
            (r_mm / self.radius_mm).powi(2)
        } else {
            0.0
        };
        // `as` saturates: NaN and negatives go to 0
        ((f * f64::from(self.spec.rings)) as u32).min(self.spec.rings - 1)
    }

    /// The sector of the angle `theta_rad` about +z from +x.
    pub fn sector_of(&self, theta_rad: f64) -> u32 {
        let tau = std::f64::consts::TAU;
        let t = theta_rad.rem_euclid(tau) / tau;
        ((t * f64::from(self.spec.sectors)) as u32).min(self.spec.sectors - 1)
    }

    /// The layer of height `z_mm`.
    pub fn layer_of(&self, z_mm: f64) -> u32 {
        let f = (z_mm - self.z_min_mm) / (self.z_max_mm - self.z_min_mm);
        ((f * f64::from(self.spec.layers)) as u32).min(self.spec.layers - 1)
    }

    /// The cell of a position (x, y, z in mm).
    pub fn locate(&self, p_mm: [f64; 3]) -> usize {
        let [x, y, z] = p_mm;
        self.index(Cell {
            ring: self.ring_of(x.hypot(y)),
            sector: self.sector_of(y.atan2(x)),
            layer: self.layer_of(z),
        })
    }

    /// Inner and outer radius of a ring, mm.
    pub fn ring_mm(&self, ring: u32) -> (f64, f64) {
        let n = f64::from(self.spec.rings);
        let at = |i: u32| self.radius_mm * (f64::from(i) / n).sqrt();
        (at(ring), at(ring + 1))
    }

    /// First and last angle of a sector, degrees.
    pub fn sector_deg(&self, sector: u32) -> (f64, f64) {
        let w = 360.0 / f64::from(self.spec.sectors);
        (w * f64::from(sector), w * f64::from(sector + 1))
    }

    /// Bottom and top of a layer, mm.
    pub fn layer_mm(&self, layer: u32) -> (f64, f64) {
        let h = (self.z_max_mm - self.z_min_mm) / f64::from(self.spec.layers);
        let at = |i: u32| {
            if i == self.spec.layers {
                self.z_max_mm
            } else {
                self.z_min_mm + h * f64::from(i)
            }
        };
        (at(layer), at(layer + 1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_located_and_bounded_as_documented() {
        let grid = Grid {
            spec: MapSpec::default(),
            radius_mm: 80.0,
            z_min_mm: 200.0,
            z_max_mm: 400.0,
        };
        assert_eq!(grid.cells(), 192);
        for i in 0..grid.cells() {
            assert_eq!(grid.index(grid.cell(i)), i);
        }
        // equal-area rings: 40, 56.57, 69.28, 80 mm
        assert_eq!(grid.ring_mm(0), (0.0, 40.0));
        assert!((grid.ring_mm(1).1 - 80.0 * 0.5f64.sqrt()).abs() < 1e-12);
        assert_eq!(grid.ring_mm(3).1, 80.0);
        assert_eq!(grid.sector_deg(1), (30.0, 60.0));
        assert_eq!(grid.layer_mm(3), (350.0, 400.0));
        let cell = |p: [f64; 3]| grid.cell(grid.locate(p));
        // on +x, inner ring, bottom layer
        assert_eq!(cell([10.0, 0.0, 200.0]), Cell::default());
        // 45°, r 50 mm (ring 1), z 399 (layer 3)
        let (s, c) = 45f64.to_radians().sin_cos();
        assert_eq!(
            cell([50.0 * c, 50.0 * s, 399.0]),
            Cell {
                ring: 1,
                sector: 1,
                layer: 3
            }
        );
        // just below +x (359°): the last sector; the rim and the top stay inside
        assert_eq!(cell([80.0, -1e-9, 400.0]).sector, 11);
        assert_eq!(cell([80.0, -1e-9, 400.0]).ring, 3);
        assert_eq!(cell([80.0, -1e-9, 400.0]).layer, 3);
        // 180° exactly: sector 6
        assert_eq!(cell([-10.0, 0.0, 300.0]).sector, 6);
        // a cylinder of radius 0: one ring
        let point = Grid {
            radius_mm: 0.0,
            ..grid
        };
        assert_eq!(point.ring_of(0.0), 0);
    }

    #[test]
    fn the_arrows_move_on_the_top_view_whatever_the_angle() {
        let spec = MapSpec::default(); // 4 rings, 12 sectors of 30°
        let at = |ring, sector| Cell {
            ring,
            sector,
            layer: 2,
        };
        // on the right half (sector 0: 0° to 30°), Right goes out
        assert_eq!(spec.beside(at(1, 0), 1, 0), at(2, 0));
        // on the left half (sector 6: 180° to 210°), Right goes in, Left out:
        // by angle alone, Left moved up there
        assert_eq!(spec.beside(at(2, 6), 1, 0), at(1, 6));
        assert_eq!(spec.beside(at(2, 6), -1, 0), at(3, 6));
        // at the top (sector 3: 90° to 120°), Up goes out, Right clockwise
        assert_eq!(spec.beside(at(1, 3), 0, 1), at(2, 3));
        assert_eq!(spec.beside(at(2, 3), 1, 0).sector, 2);
        // at the bottom (sector 9: 270° to 300°), Up goes in
        assert_eq!(spec.beside(at(2, 9), 0, 1), at(1, 9));
        // through the centre: the inner ring's opposite side
        let across = spec.beside(at(0, 0), -1, 0);
        assert_eq!((across.ring, across.layer), (0, 2));
        assert_ne!(across.sector, 0);
        // at the rim, outwards: the cell stays
        assert_eq!(spec.beside(at(3, 0), 1, 0), at(3, 0));
        // every move from every cell ends in a cell of the cut
        for ring in 0..4 {
            for sector in 0..12 {
                for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                    let c = spec.beside(at(ring, sector), dx, dy);
                    assert!(c.ring < 4 && c.sector < 12 && c.layer == 2, "{c:?}");
                }
            }
        }
    }

    #[test]
    fn a_cut_is_refused_with_the_axis_named() {
        assert_eq!(MapSpec::default().validate(), Ok(()));
        let zero = MapSpec {
            rings: 0,
            ..MapSpec::default()
        };
        assert_eq!(
            zero.validate().unwrap_err().to_string(),
            "rings = 0: must be from 1 to 64"
        );
        let many = MapSpec {
            rings: 64,
            sectors: 64,
            layers: 2,
        };
        assert!(
            many.validate()
                .unwrap_err()
                .to_string()
                .contains("8192 cells: at most 4096")
        );
    }
}
