//! What a picture shows and how it looks: the view, the colours, the inset's size.

use searoom_sim::Vec2;

use crate::raster::Rgb;

/// What part of the world the picture shows. North is always up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum View {
    /// Centred on own ship; `span_m` metres across the image's shorter side.
    FollowOwn {
        /// Metres across the shorter side.
        span_m: f64,
    },
    /// A fixed window.
    Fixed {
        /// World point at the image centre (m).
        center: Vec2,
        /// Metres across the shorter side.
        span_m: f64,
    },
    /// The scenario's bounds if it has them, else every ship, obstacle and the goal, with a
    /// margin.
    FitScenario,
}

/// Colours of everything drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Colours {
    /// Open water.
    pub water: Rgb,
    /// Static obstacles.
    pub land: Rgb,
    /// The scenario's box outline.
    pub bounds: Rgb,
    /// Own ship's hull, safety disc and trail.
    pub own: Rgb,
    /// Targets' hulls, safety discs and trails.
    pub target: Rgb,
    /// Own ship's goal.
    pub goal: Rgb,
    /// Text and the scale bar.
    pub text: Rgb,
    /// Behind labels.
    pub label_background: Rgb,
    /// Head-on label.
    pub head_on: Rgb,
    /// Give-way and overtaking labels (own ship must act).
    pub give_way: Rgb,
    /// Stand-on and overtaken labels (own ship keeps course).
    pub stand_on: Rgb,
    /// Velocity panel background.
    pub panel: Rgb,
    /// Velocity panel border.
    pub panel_border: Rgb,
    /// Velocity axes and the speed ring.
    pub axes: Rgb,
    /// Own VCS.
    pub vcs: Rgb,
    /// VO cones (and the VO half of a HIVO).
    pub vo: Rgb,
    /// IVO cones (and the IVO half of a HIVO).
    pub ivo: Rgb,
    /// The commanded velocity.
    pub commanded: Rgb,
    /// The executed velocity.
    pub executed: Rgb,
}

impl Default for Colours {
    /// A light chart palette: pale water, sand land, green own ship, slate targets; warm cones
    /// (red VO, orange IVO) over a green VCS, blue command, magenta executed velocity.
    fn default() -> Self {
        Self {
            water: Rgb([206, 226, 241]),
            land: Rgb([205, 186, 140]),
            bounds: Rgb([120, 140, 160]),
            own: Rgb([0, 140, 80]),
            target: Rgb([55, 65, 90]),
            goal: Rgb([230, 150, 0]),
            text: Rgb([20, 24, 32]),
            label_background: Rgb([255, 255, 255]),
            head_on: Rgb([200, 90, 0]),
            give_way: Rgb([200, 20, 20]),
            stand_on: Rgb([20, 80, 200]),
            panel: Rgb([250, 250, 248]),
            panel_border: Rgb([40, 44, 52]),
            axes: Rgb([150, 150, 150]),
            vcs: Rgb([60, 170, 90]),
            vo: Rgb([215, 35, 35]),
            ivo: Rgb([245, 145, 20]),
            commanded: Rgb([30, 90, 220]),
            executed: Rgb([170, 0, 170]),
        }
    }
}

/// How the picture is laid out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderConfig {
    /// Which part of the world.
    pub view: View,
    /// Whether to draw the velocity inset.
    pub show_panel: bool,
    /// Side of the (square, top-right) inset as a fraction of the image's shorter side.
    pub panel_fraction: f64,
    /// Colours.
    pub colours: Colours,
    /// Hulls shorter than this on screen are scaled up to it (px), so that small craft stay
    /// visible at wide views.
    pub min_hull_px: f64,
    /// Length of the velocity line drawn ahead of each ship (s of travel; 0: none).
    pub velocity_lead: f64,
}

impl Default for RenderConfig {
    fn default() -> Self {
        Self {
            view: View::FollowOwn { span_m: 1000.0 },
            show_panel: true,
            panel_fraction: 0.36,
            colours: Colours::default(),
            min_hull_px: 12.0,
            velocity_lead: 60.0,
        }
    }
}
