//! The backend-neutral picture: axis-aligned rectangles, lines, sample-and-hold step curves and
//! text, in pixel coordinates (y down).

/// An opaque colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// The colour mixed 65 % towards white (area fills under a darker outline).
    pub fn tint(self) -> Rgb {
        let mix = |c: u8| (c as u16 + (255 - c as u16) * 65 / 100) as u8;
        Rgb(mix(self.0), mix(self.1), mix(self.2))
    }
    /// `#rrggbb`.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// Text sizes; the PNG font is a 5×7 bitmap scaled by an integer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TextSize {
    Small,
    Normal,
    Large,
}

impl TextSize {
    /// Bitmap scale factor in the PNG.
    pub fn scale(self) -> u32 {
        match self {
            TextSize::Small => 2,
            TextSize::Normal => 2,
            TextSize::Large => 3,
        }
    }
    /// Horizontal advance of one character in the PNG (6 font columns per character).
    pub fn advance(self) -> f32 {
        6.0 * self.scale() as f32
    }
    /// Font size in the SVG.
    pub fn svg_px(self) -> u32 {
        match self {
            TextSize::Small => 12,
            TextSize::Normal => 14,
            TextSize::Large => 20,
        }
    }
}

/// Where a text's x coordinate is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    Start,
    Middle,
    End,
}

/// One thing to draw.
#[derive(Clone, Debug)]
pub enum Shape {
    Rect {
        x: f32,
        y: f32,
        w: f32,
        h: f32,
        color: Rgb,
    },
    /// Horizontal or vertical, 1 px.
    Line {
        x1: f32,
        y1: f32,
        x2: f32,
        y2: f32,
        color: Rgb,
    },
    /// Value `ys[i]` holds from `xs[i]` to `xs[i + 1]` (the last one to `x_end`); optional fill
    /// down to `base` and optional outline (2 px).
    Steps {
        xs: Vec<f32>,
        ys: Vec<f32>,
        x_end: f32,
        base: f32,
        fill: Option<Rgb>,
        stroke: Option<Rgb>,
    },
    /// `y` is the baseline.
    Text {
        x: f32,
        y: f32,
        size: TextSize,
        anchor: Anchor,
        text: String,
        color: Rgb,
    },
}

/// A picture: size, background and shapes in drawing order.
#[derive(Clone, Debug)]
pub struct Scene {
    pub width: f32,
    pub height: f32,
    pub background: Rgb,
    pub shapes: Vec<Shape>,
}

impl Scene {
    pub fn new(width: f32, height: f32, background: Rgb) -> Self {
        Self { width, height, background, shapes: Vec::new() }
    }
    pub fn push(&mut self, shape: Shape) {
        self.shapes.push(shape);
    }
    pub fn extend(&mut self, shapes: Vec<Shape>) {
        self.shapes.extend(shapes);
    }
}
