//! One picture of a scene through a problem's cameras, side by side under a caption: an
//! orthographic projection of every mesh and bone, triangles and bone segments painted from
//! far to near (the painter's algorithm), triangles flat-shaded by a fixed light, drawn
//! headless with plotters into an RGB buffer.

use physics_envs::{Camera, Part, Plane, Scene};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::plot::{FONT, font_ready};

/// Pixels across one camera's picture.
pub const CAMERA_WIDTH_PX: u32 = 320;

/// Height of the caption band above the pictures, px.
const CAPTION_PX: u32 = 36;

const BACKGROUND: RGBColor = RGBColor(246, 246, 242);
const GROUND: RGBColor = RGBColor(214, 206, 188);
const GRID: RGBColor = RGBColor(205, 205, 200);

/// Light direction (world frame, towards the light), normalised when used.
const LIGHT: [f32; 3] = [-0.3, -0.5, 1.0];

/// Base colour of each part.
fn colour(part: Part) -> [f32; 3] {
    match part {
        Part::Robot => [230.0, 140.0, 40.0],
        Part::Object => [40.0, 110.0, 200.0],
        Part::Fixture => [150.0, 105.0, 70.0],
        Part::Scenery => [165.0, 165.0, 160.0],
        Part::Goal => [30.0, 170.0, 70.0],
    }
}

/// Lambert shading with an ambient floor, both faces lit alike.
fn shade(part: Part, normal: [f32; 3]) -> RGBColor {
    let norm = |v: [f32; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let (nl, nn) = (norm(LIGHT), norm(normal));
    let cos = if nn > 0.0 {
        (0..3).map(|i| LIGHT[i] * normal[i]).sum::<f32>().abs() / (nl * nn)
    } else {
        0.0
    };
    let [r, g, b] = colour(part).map(|c| (c * (0.5 + 0.5 * cos)).round() as u8);
    RGBColor(r, g, b)
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Something painted, in pixels.
enum Item {
    /// A filled triangle.
    Triangle([(i32, i32); 3], RGBColor),
    /// A bone segment of a width, px.
    Segment([(i32, i32); 2], u32),
}

/// The picture layout of a problem's cameras.
#[derive(Debug, Clone, PartialEq)]
pub struct Film {
    cameras: Vec<Camera>,
    /// Pixels per metre of each camera.
    scales: Vec<f32>,
    /// (width, height) of each camera's picture, px.
    sizes: Vec<(u32, u32)>,
}

impl Film {
    /// The layout of `cameras`, each [`CAMERA_WIDTH_PX`] wide and as high as its aspect asks.
    pub fn new(cameras: &[Camera]) -> Self {
        let scales: Vec<f32> = cameras
            .iter()
            .map(|c| CAMERA_WIDTH_PX as f32 / (2.0 * c.half_width))
            .collect();
        let sizes = cameras
            .iter()
            .zip(&scales)
            .map(|(c, s)| {
                (
                    CAMERA_WIDTH_PX,
                    (2.0 * c.half_height * s).round().max(1.0) as u32,
                )
            })
            .collect();
        Self {
            cameras: cameras.to_vec(),
            scales,
            sizes,
        }
    }

    /// The whole picture's (width, height), px.
    pub fn size(&self) -> (u32, u32) {
        let w: u32 = self.sizes.iter().map(|s| s.0).sum();
        let h = self.sizes.iter().map(|s| s.1).max().unwrap_or(0);
        (w.max(1), h + CAPTION_PX)
    }

    /// Draws `scene` under `caption` (two lines at most) into `rgb`, `size()` pixels of RGB.
    pub fn draw(&self, scene: &Scene, caption: &[String], rgb: &mut [u8]) -> Result<(), String> {
        if !font_ready() {
            return Err("the embedded DejaVu Sans did not load".into());
        }
        let (w, h) = self.size();
        if rgb.len() != (w * h * 3) as usize {
            return Err(format!("a {w}×{h} picture needs {} bytes", w * h * 3));
        }
        let root = BitMapBackend::with_buffer(rgb, (w, h)).into_drawing_area();
        root.fill(&BACKGROUND).map_err(|e| e.to_string())?;
        let (band, pictures) = root.split_vertically(CAPTION_PX);
        for (line, text) in caption.iter().take(2).enumerate() {
            band.draw(&Text::new(
                text.as_str(),
                (6, 3 + 16 * line as i32),
                (FONT, 13).into_font().color(&BLACK),
            ))
            .map_err(|e| e.to_string())?;
        }
        let mut x0 = 0;
        for (k, camera) in self.cameras.iter().enumerate() {
            let (cw, ch) = self.sizes[k];
            let area = pictures.clone().shrink((x0, 0), (cw, ch));
            self.draw_camera(&area, k, camera, scene)
                .map_err(|e| e.to_string())?;
            x0 += cw as i32;
        }
        root.present().map_err(|e| e.to_string())
    }

    /// The picture centre of `camera`: its centre, or the robot's mean vertex in x and y.
    fn center(camera: &Camera, scene: &Scene) -> [f32; 3] {
        let mut c = camera.center;
        if camera.follow {
            let robot = scene
                .meshes
                .iter()
                .filter(|m| m.part == Part::Robot)
                .flat_map(|m| &m.vertices);
            let (mut sum, mut n) = ([0.0f32; 2], 0usize);
            for v in robot {
                sum[0] += v[0];
                sum[1] += v[1];
                n += 1;
            }
            if n > 0 {
                c[0] = sum[0] / n as f32;
                c[1] = sum[1] / n as f32;
            }
        }
        c
    }

    fn draw_camera<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        k: usize,
        camera: &Camera,
        scene: &Scene,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let ([right, up], depth, near_is_larger) = camera.plane.axes();
        let (cw, ch) = self.sizes[k];
        let s = self.scales[k];
        let c = Self::center(camera, scene);
        let px = |p: [f32; 3]| -> (i32, i32) {
            (
                ((p[right] - c[right]) * s + cw as f32 / 2.0).round() as i32,
                (ch as f32 / 2.0 - (p[up] - c[up]) * s).round() as i32,
            )
        };
        if camera.ground {
            self.draw_ground(area, camera, c, s, (cw, ch))?;
        }
        let cut = |vs: &[[f32; 3]]| {
            camera.near_cut.is_some_and(|cut| {
                vs.iter().all(|v| {
                    if near_is_larger {
                        v[depth] > cut
                    } else {
                        v[depth] < cut
                    }
                })
            })
        };
        let mut items: Vec<(f32, Item)> = Vec::new();
        for bone in &scene.bones {
            let width = (2.0 * bone.radius * s).round().max(1.0) as u32;
            for pair in bone.points.windows(2) {
                let key = (pair[0][depth] + pair[1][depth]) / 2.0;
                let item = Item::Segment([px(pair[0]), px(pair[1])], width);
                items.push((key, item));
            }
        }
        for mesh in &scene.meshes {
            for t in &mesh.triangles {
                let [a, b, d] = t.map(|i| mesh.vertices[i as usize]);
                if cut(&[a, b, d]) {
                    continue;
                }
                let pts = [px(a), px(b), px(d)];
                let off = |i: usize, lim: u32| {
                    pts.iter().all(|p| [p.0, p.1][i] < 0)
                        || pts.iter().all(|p| [p.0, p.1][i] >= lim as i32)
                };
                if off(0, cw) || off(1, ch) {
                    continue;
                }
                let key = (a[depth] + b[depth] + d[depth]) / 3.0;
                let normal = cross(sub(b, a), sub(d, a));
                items.push((key, Item::Triangle(pts, shade(mesh.part, normal))));
            }
        }
        // far to near: ascending depth when larger values are nearer
        items.sort_by(|x, y| {
            let o = x.0.total_cmp(&y.0);
            if near_is_larger { o } else { o.reverse() }
        });
        let [r, g, b] = colour(Part::Robot).map(|c| (0.8 * c).round() as u8);
        let bone_colour = RGBColor(r, g, b);
        for (_, item) in items {
            match item {
                Item::Triangle(pts, colour) => {
                    area.draw(&Polygon::new(pts.to_vec(), colour.filled()))?;
                }
                Item::Segment([p, q], width) => {
                    let style = bone_colour.stroke_width(width);
                    area.draw(&PathElement::new([p, q], style))?;
                    for end in [p, q] {
                        area.draw(&Circle::new(end, width / 2, bone_colour.filled()))?;
                    }
                }
            }
        }
        Ok(())
    }

    /// The ground z = 0: filled below a line with 0.5 m ticks from the side, a 1 m grid from
    /// above.
    fn draw_ground<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        camera: &Camera,
        c: [f32; 3],
        s: f32,
        (cw, ch): (u32, u32),
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let ([right, up], _, _) = camera.plane.axes();
        let to_x = |x: f32| ((x - c[right]) * s + cw as f32 / 2.0).round() as i32;
        let to_y = |y: f32| (ch as f32 / 2.0 - (y - c[up]) * s).round() as i32;
        let span = |centre: f32, half: f32, step: f32| {
            let first = ((centre - half) / step).floor() as i64;
            let last = ((centre + half) / step).ceil() as i64;
            (first..=last).map(move |i| i as f32 * step)
        };
        let half_w = cw as f32 / (2.0 * s);
        let half_h = ch as f32 / (2.0 * s);
        if camera.plane == Plane::Xy {
            for x in span(c[right], half_w, 1.0) {
                let x = to_x(x);
                area.draw(&PathElement::new([(x, 0), (x, ch as i32)], GRID))?;
            }
            for y in span(c[up], half_h, 1.0) {
                let y = to_y(y);
                area.draw(&PathElement::new([(0, y), (cw as i32, y)], GRID))?;
            }
        } else {
            let z0 = to_y(0.0);
            area.draw(&Rectangle::new(
                [(0, z0), (cw as i32, ch as i32)],
                GROUND.filled(),
            ))?;
            for x in span(c[right], half_w, 0.5) {
                let x = to_x(x);
                area.draw(&PathElement::new([(x, z0), (x, z0 + 6)], BLACK.mix(0.6)))?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use physics_envs::Mesh;

    fn camera(plane: Plane) -> Camera {
        Camera::fixed(plane, 1.0, 0.5, [0.0; 3])
    }

    /// A square of side 2·h at height z in the xy plane.
    fn square(part: Part, h: f32, z: f32) -> Mesh {
        Mesh {
            part,
            vertices: vec![[-h, -h, z], [h, -h, z], [h, h, z], [-h, h, z]],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
        }
    }

    fn pixel(film: &Film, rgb: &[u8], x: u32, y: u32) -> [u8; 3] {
        let (w, _) = film.size();
        let i = ((y + CAPTION_PX) * w + x) as usize * 3;
        [rgb[i], rgb[i + 1], rgb[i + 2]]
    }

    #[test]
    fn nearer_triangles_are_painted_over_farther_ones_from_above() {
        let film = Film::new(&[camera(Plane::Xy)]);
        assert_eq!(film.size(), (CAMERA_WIDTH_PX, 160 + CAPTION_PX));
        let (w, h) = film.size();
        let mut rgb = vec![0; (w * h * 3) as usize];
        let scene = Scene {
            // the goal square above the larger scenery square, listed first
            meshes: vec![
                square(Part::Goal, 0.1, 0.5),
                square(Part::Scenery, 0.3, 0.0),
            ],
            ..Scene::default()
        };
        film.draw(&scene, &["caption".into()], &mut rgb).unwrap();
        // the picture's centre is the goal's; 0.2 m off it (32 px) the scenery; a corner is empty
        let centre = pixel(&film, &rgb, 160, 80);
        let aside = pixel(&film, &rgb, 160 + 32, 80);
        let corner = pixel(&film, &rgb, 2, 2);
        assert!(centre[1] > centre[0] && centre[1] > centre[2], "{centre:?}");
        assert!(
            aside[0] == aside[1] || aside[0].abs_diff(aside[1]) < 10,
            "{aside:?}"
        );
        assert_ne!(aside, centre);
        let bg = [BACKGROUND.0, BACKGROUND.1, BACKGROUND.2];
        assert_eq!(corner, bg);
        assert_ne!(aside, bg);

        // cut away everything above z = 0.4: the scenery shows through where the goal was
        let cut = Film::new(&[Camera {
            near_cut: Some(0.4),
            ..camera(Plane::Xy)
        }]);
        cut.draw(&scene, &[], &mut rgb).unwrap();
        assert_eq!(pixel(&cut, &rgb, 160, 80), aside);
    }

    #[test]
    fn a_following_camera_centres_the_robot_and_the_sizes_are_checked() {
        let mut follow = camera(Plane::Xz);
        follow.follow = true;
        let mut robot = square(Part::Robot, 0.05, 0.0);
        for v in &mut robot.vertices {
            v[0] += 7.0;
        }
        let scene = Scene {
            meshes: vec![robot],
            ..Scene::default()
        };
        assert_eq!(Film::center(&follow, &scene), [7.0, 0.0, 0.0]);
        let film = Film::new(&[follow, camera(Plane::Yz)]);
        assert_eq!(film.size(), (2 * CAMERA_WIDTH_PX, 160 + CAPTION_PX));
        let err = film.draw(&scene, &[], &mut [0; 3]).unwrap_err();
        assert!(err.contains("needs"), "{err}");
    }
}
