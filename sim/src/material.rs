//! Surface appearance: two colours and a solid texture evaluated at the surface point in the
//! solid's local frame, so the pattern moves rigidly with the solid (what optical flow needs),
//! plus a specular strength. Colours are sRGB-ish 0–255.

/// How the two colours of a material are laid out over the solid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Texture {
    /// Colour `a` only.
    Solid,
    /// A 3-D checkerboard of cubes `size` metres wide.
    Checker { size: f32 },
    /// Bands across the local z axis, `period` metres.
    Bands { period: f32 },
    /// Cells `size` wide, each a random mix of `a` and `b` (skin, cloth, foliage).
    Mottled { size: f32 },
}

/// Colours, texture and shine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    pub a: [f32; 3],
    pub b: [f32; 3],
    pub texture: Texture,
    /// Strength of the specular highlight (0 = matte).
    pub specular: f32,
}

impl Material {
    pub const fn solid(a: [f32; 3]) -> Self {
        Self {
            a,
            b: a,
            texture: Texture::Solid,
            specular: 0.0,
        }
    }

    pub const fn checker(a: [f32; 3], b: [f32; 3], size: f32) -> Self {
        Self {
            a,
            b,
            texture: Texture::Checker { size },
            specular: 0.0,
        }
    }

    pub const fn bands(a: [f32; 3], b: [f32; 3], period: f32) -> Self {
        Self {
            a,
            b,
            texture: Texture::Bands { period },
            specular: 0.0,
        }
    }

    pub const fn mottled(a: [f32; 3], b: [f32; 3], size: f32) -> Self {
        Self {
            a,
            b,
            texture: Texture::Mottled { size },
            specular: 0.0,
        }
    }

    pub const fn shiny(mut self, specular: f32) -> Self {
        self.specular = specular;
        self
    }

    /// The albedo at local point `p`.
    #[inline(always)]
    pub fn albedo(&self, p: [f32; 3]) -> [f32; 3] {
        let w = match self.texture {
            Texture::Solid => return self.a,
            Texture::Checker { size } => {
                let inv = 1.0 / size;
                let s = (p[0] * inv).floor() as i32
                    + (p[1] * inv).floor() as i32
                    + (p[2] * inv).floor() as i32;
                (s & 1) as f32
            }
            Texture::Bands { period } => ((p[2] / period).floor() as i32 & 1) as f32,
            Texture::Mottled { size } => {
                let inv = 1.0 / size;
                let h = hash3(
                    (p[0] * inv).floor() as i32,
                    (p[1] * inv).floor() as i32,
                    (p[2] * inv).floor() as i32,
                );
                (h & 0xff) as f32 / 255.0
            }
        };
        [
            self.a[0] + (self.b[0] - self.a[0]) * w,
            self.a[1] + (self.b[1] - self.a[1]) * w,
            self.a[2] + (self.b[2] - self.a[2]) * w,
        ]
    }
}

/// A well-mixed hash of three integers.
#[inline]
pub fn hash3(x: i32, y: i32, z: i32) -> u32 {
    let mut h = (x as u32).wrapping_mul(0x8da6_b343)
        ^ (y as u32).wrapping_mul(0xd816_3841)
        ^ (z as u32).wrapping_mul(0xcb1a_b31f);
    h ^= h >> 13;
    h = h.wrapping_mul(0x5bd1_e995);
    h ^ (h >> 15)
}

/// The palette of the scenes.
pub mod palette {
    use super::Material;

    /// TIAGo's white covers, with a grey checker so their motion shows in optical flow.
    pub const TIAGO_WHITE: Material =
        Material::checker([232.0, 232.0, 228.0], [168.0, 170.0, 172.0], 0.035).shiny(0.35);
    /// TIAGo's dark joints and base.
    pub const TIAGO_DARK: Material =
        Material::checker([58.0, 60.0, 64.0], [92.0, 94.0, 98.0], 0.04).shiny(0.25);
    /// The end effector: orange and white, easy to tell in a frame.
    pub const TIAGO_HAND: Material =
        Material::checker([245.0, 130.0, 30.0], [250.0, 215.0, 165.0], 0.025).shiny(0.3);
    /// The head camera's black visor.
    pub const VISOR: Material = Material::solid([25.0, 25.0, 30.0]).shiny(0.6);
    /// The base's grey bumper.
    pub const TIAGO_GREY: Material =
        Material::mottled([120.0, 122.0, 126.0], [104.0, 106.0, 110.0], 0.05);

    pub const SKIN: Material =
        Material::mottled([222.0, 172.0, 140.0], [196.0, 142.0, 112.0], 0.012);
    pub const HAIR: Material = Material::mottled([60.0, 42.0, 30.0], [38.0, 26.0, 20.0], 0.01);
    pub const SHIRT: Material = Material::bands([40.0, 90.0, 170.0], [230.0, 230.0, 230.0], 0.04);
    pub const SHIRT_RED: Material =
        Material::bands([180.0, 40.0, 40.0], [240.0, 200.0, 60.0], 0.05);
    pub const TROUSERS: Material = Material::mottled([45.0, 50.0, 70.0], [35.0, 38.0, 55.0], 0.03);
    pub const SHOES: Material = Material::solid([30.0, 28.0, 26.0]);

    pub const MIRROR_FRAME: Material =
        Material::bands([92.0, 60.0, 35.0], [120.0, 82.0, 50.0], 0.02).shiny(0.2);
    pub const WOOD: Material = Material::bands([150.0, 105.0, 65.0], [128.0, 88.0, 52.0], 0.03);
    pub const METAL: Material = Material::solid([150.0, 150.0, 155.0]).shiny(0.5);
    pub const POT: Material = Material::bands([170.0, 80.0, 50.0], [150.0, 66.0, 40.0], 0.05);
    pub const LEAVES: Material = Material::mottled([50.0, 120.0, 45.0], [30.0, 80.0, 30.0], 0.04);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn textures_use_both_colours_and_move_with_the_local_point() {
        let m = Material::checker([0.0; 3], [255.0; 3], 0.1);
        assert_eq!(m.albedo([0.05, 0.05, 0.05]), [0.0; 3]);
        assert_eq!(m.albedo([0.15, 0.05, 0.05]), [255.0; 3]);
        let b = Material::bands([0.0; 3], [10.0; 3], 0.1);
        assert_eq!(b.albedo([5.0, 5.0, 0.05]), [0.0; 3]);
        assert_eq!(b.albedo([5.0, 5.0, 0.15]), [10.0; 3]);
        let s = Material::mottled([0.0; 3], [255.0; 3], 0.1);
        let cells: Vec<f32> = (0..20)
            .map(|i| s.albedo([i as f32 * 0.1 + 0.05, 0.0, 0.0])[0])
            .collect();
        assert!(cells.iter().any(|&c| c < 100.0) && cells.iter().any(|&c| c > 155.0));
        assert_eq!(
            Material::solid([1.0, 2.0, 3.0]).albedo([9.0; 3]),
            [1.0, 2.0, 3.0]
        );
    }
}
