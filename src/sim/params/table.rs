//! The machinery behind the parameter table in `params/mod.rs`: one declaration per field gives
//! the struct, its defaults, ranges, validation, `set` by name, field lookup by name (as
//! bevy_reflect does), the README's table and the panel's widget specs.

use crate::sim::params::{Attachment, Integrator, ParamError, Params};
use std::fmt::Display;
use std::ops::RangeInclusive;

/// Where a parameter belongs: changing a [`Group::Mesh`] field rebuilds the cloth, any other
/// takes effect on the next step without a jump.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// The grid's shape: changing it rebuilds the cloth.
    Mesh,
    /// What the cloth is made of: mass, springs, damping.
    Material,
    /// Gravity, air and wind.
    Air,
    /// The stages and their knobs.
    Solver,
    /// The pole, the ground and the cloth's contact with them and itself.
    Contact,
}

/// Where the panel shows a parameter, in the panel's order: the paper's own knobs first,
/// the stage switches and the knobs of the additions last, folded away.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// The paper's controls: α, μ, k and the mesh (under the method menu).
    Paper,
    /// Steps, passes and τc.
    Solver,
    /// The cloth's material and the air.
    Cloth,
    /// How the mouse pulls the cloth.
    Mouse,
    /// The stage switches and the knobs of the additions (contact, XPBD), folded away.
    Advanced,
}

impl Place {
    /// Every place in the panel's order.
    pub const ALL: [Place; 5] = [
        Place::Paper,
        Place::Solver,
        Place::Cloth,
        Place::Mouse,
        Place::Advanced,
    ];
}

/// Always shown.
fn always(_: &Params) -> bool {
    true
}

/// How the panel shows a parameter: label, tooltip, where and when, and, for sliders, the
/// range the slider spans (which may be narrower than the range that validation accepts).
#[derive(Debug, Clone, Copy)]
pub struct Widget {
    /// The label next to the control.
    pub label: &'static str,
    /// The tooltip: what the control does to the cloth.
    pub tip: &'static str,
    /// The slider's span, in the field's units; `None` spans the field's whole range.
    pub span: Option<(f64, f64)>,
    /// A logarithmic slider.
    pub log: bool,
    /// The slider shows the value times this (1000 shows seconds as milliseconds).
    pub scale: f64,
    /// Where the panel shows it.
    pub place: Place,
    /// Whether the panel shows it with these parameters (a knob of a stage that is off is
    /// hidden).
    pub shown: fn(&Params) -> bool,
}

impl Widget {
    /// A control spanning the field's range.
    pub const fn new(label: &'static str, tip: &'static str) -> Widget {
        Widget {
            label,
            tip,
            span: None,
            log: false,
            scale: 1.0,
            place: Place::Solver,
            shown: always,
        }
    }

    /// Shown in `place` (the solver's by default).
    pub const fn at(mut self, place: Place) -> Widget {
        self.place = place;
        self
    }

    /// Shown only while `shown` holds for the parameters.
    pub const fn shown_if(mut self, shown: fn(&Params) -> bool) -> Widget {
        self.shown = shown;
        self
    }

    /// The slider spans `min ..= max` (displayed units) instead of the field's range.
    pub const fn span(mut self, min: f64, max: f64) -> Widget {
        self.span = Some((min, max));
        self
    }

    /// A logarithmic slider.
    pub const fn log(mut self) -> Widget {
        self.log = true;
        self
    }

    /// The slider shows the value times `scale`.
    pub const fn scaled(mut self, scale: f64) -> Widget {
        self.scale = scale;
        self
    }
}

/// One parameter as the table declares it.
#[derive(Debug, Clone, Copy)]
pub struct ParamSpec {
    /// The field name, as in scenario files and `--set`.
    pub name: &'static str,
    /// Rebuild or not.
    pub group: Group,
    /// What it does to the cloth (the field's doc comment, one line per source line).
    pub doc: &'static str,
    /// The accepted range, if it has one.
    pub range: Option<(f64, f64)>,
    /// How the panel shows it, if it does.
    pub widget: Option<Widget>,
}

impl ParamSpec {
    /// The doc comment as one paragraph.
    pub fn description(&self) -> String {
        self.doc.split_whitespace().collect::<Vec<_>>().join(" ")
    }
}

/// A mutable view of one field, found by name, so the panel can draw any of them.
#[derive(Debug)]
pub enum FieldMut<'a> {
    /// A real number.
    F32(&'a mut f32),
    /// A count.
    U32(&'a mut u32),
    /// A grid size.
    Usize(&'a mut usize),
    /// A seed.
    U64(&'a mut u64),
    /// A switch.
    Bool(&'a mut bool),
    /// The time integrator.
    Integrator(&'a mut Integrator),
    /// The attached points.
    Attachment(&'a mut Attachment),
}

/// What every parameter type does for the table: parse from text, show as text, and be
/// viewed mutably.
pub trait ParamValue: Sized + PartialEq {
    /// What `set` accepts, for the error message ("a number").
    const EXPECTED: &'static str;
    /// Read from `--set` text.
    fn parse_text(text: &str) -> Option<Self>;
    /// As written in the README and in errors.
    fn text(&self) -> String;
    /// Text that `parse_text` reads back to this very value (a recording's `set`).
    fn exact_text(&self) -> String {
        self.text()
    }
    /// A mutable view for the panel.
    fn field_mut(&mut self) -> FieldMut<'_>;
}

/// A real number in its shortest readable form: `0.05`, `4e-6`, `2.5e5`, `0.0333`.
pub fn number_text(x: f32) -> String {
    if x == 0.0 || !x.is_finite() {
        return x.to_string();
    }
    if x.abs() >= 1.0e5 || x.abs() < 1.0e-3 {
        return format!("{x:e}");
    }
    let plain = x.to_string();
    if plain.len() <= 7 {
        return plain;
    }
    let short = format!("{x:.4}");
    short
        .trim_end_matches('0')
        .trim_end_matches('.')
        .to_string()
}

impl ParamValue for f32 {
    const EXPECTED: &'static str = "a number";
    fn parse_text(text: &str) -> Option<Self> {
        text.parse().ok()
    }
    fn text(&self) -> String {
        number_text(*self)
    }
    fn exact_text(&self) -> String {
        // Rust writes the shortest decimal that parses back to the same f32.
        self.to_string()
    }
    fn field_mut(&mut self) -> FieldMut<'_> {
        FieldMut::F32(self)
    }
}

macro_rules! whole_number {
    ($ty:ty, $variant:ident) => {
        impl ParamValue for $ty {
            const EXPECTED: &'static str = "a whole number";
            fn parse_text(text: &str) -> Option<Self> {
                text.parse().ok()
            }
            fn text(&self) -> String {
                self.to_string()
            }
            fn field_mut(&mut self) -> FieldMut<'_> {
                FieldMut::$variant(self)
            }
        }
    };
}
whole_number!(u32, U32);
whole_number!(usize, Usize);
whole_number!(u64, U64);

impl ParamValue for bool {
    const EXPECTED: &'static str = "true or false";
    fn parse_text(text: &str) -> Option<Self> {
        text.parse().ok()
    }
    fn text(&self) -> String {
        self.to_string()
    }
    fn field_mut(&mut self) -> FieldMut<'_> {
        FieldMut::Bool(self)
    }
}

macro_rules! named_value {
    ($ty:ident, $expected:literal) => {
        impl ParamValue for $ty {
            const EXPECTED: &'static str = $expected;
            fn parse_text(text: &str) -> Option<Self> {
                text.parse().ok()
            }
            fn text(&self) -> String {
                self.to_string()
            }
            fn field_mut(&mut self) -> FieldMut<'_> {
                FieldMut::$ty(self)
            }
        }
    };
}
named_value!(Integrator, "kang, explicit or xpbd");
named_value!(Attachment, "corners or edge");

/// A numeric type with a range to check.
pub trait Ranged: ParamValue + PartialOrd + Copy {
    /// False for NaN and infinities, which no range holds.
    fn finite(self) -> bool {
        true
    }
}
impl Ranged for f32 {
    fn finite(self) -> bool {
        self.is_finite()
    }
}
impl Ranged for u32 {}
impl Ranged for usize {}

/// A range as the README and the errors write it: `0 ..= 1e6`.
pub fn range_text<T: Ranged>(r: &RangeInclusive<T>) -> String {
    format!("{} ..= {}", r.start().text(), r.end().text())
}

/// `value` lies in `r` (and is finite), or the error names the field, value and range.
pub fn check_range<T: Ranged + Display>(
    field: &'static str,
    value: T,
    r: RangeInclusive<T>,
) -> Result<(), ParamError> {
    if value.finite() && r.contains(&value) {
        Ok(())
    } else {
        Err(ParamError::OutOfRange {
            field,
            value: value.to_string(),
            range: range_text(&r),
        })
    }
}

/// Read `text` as the field's type, or say what the field accepts.
pub fn parse_value<T: ParamValue>(field: &'static str, text: &str) -> Result<T, ParamError> {
    T::parse_text(text.trim()).ok_or_else(|| ParamError::BadValue {
        field,
        value: text.to_string(),
        expected: T::EXPECTED.to_string(),
    })
}

/// `Some(x)` when the table gave an `x`, else `None`.
macro_rules! optional {
    () => {
        None
    };
    ($e:expr) => {
        Some($e)
    };
}

/// Declare the parameters once: each entry is its doc comment, `[Group] name: Type =
/// default`, then optionally `, range R` (a `RangeInclusive` const) and `, widget W`.
macro_rules! declare_params {
    (
        $(#[$meta:meta])*
        pub struct $Struct:ident {
            $(
                $(#[doc = $doc:literal])+
                [$group:ident] $name:ident : $ty:ty = $default:expr
                $(, range $range:expr)?
                $(, widget $widget:expr)?
                ;
            )+
        }
    ) => {
        $(#[$meta])*
        pub struct $Struct {
            $( $(#[doc = $doc])+ pub $name: $ty, )+
        }

        /// Every parameter in declaration order, as the table declares it.
        pub const PARAM_SPECS: &[$crate::sim::params::ParamSpec] = &[
            $( $crate::sim::params::ParamSpec {
                name: stringify!($name),
                group: $crate::sim::params::Group::$group,
                doc: concat!($($doc, "\n"),+),
                range: optional!($( (*$range.start() as f64, *$range.end() as f64) )?),
                widget: optional!($($widget)?),
            }, )+
        ];

        impl $Struct {
            /// The table's defaults: drape's scene with the paper's solver knobs, where every
            /// preset starts.
            fn table_defaults() -> $Struct {
                $Struct { $( $name: $default, )+ }
            }

            /// Check every field against its range; the error names the first bad field.
            pub fn validate(&self) -> Result<(), ParamError> {
                $( $( $crate::sim::params::check_range(stringify!($name), self.$name, $range)?; )? )+
                Ok(())
            }

            /// Set the field `name` from text; false when no field has that name.
            fn set_field(&mut self, name: &str, text: &str) -> Result<bool, ParamError> {
                match name {
                    $( stringify!($name) => {
                        self.$name = $crate::sim::params::parse_value(stringify!($name), text)?
                    } )+
                    _ => return Ok(false),
                }
                Ok(true)
            }

            /// A mutable view of the field `name`, for controls that find fields by name.
            pub fn field_mut(&mut self, name: &str) -> Option<$crate::sim::params::FieldMut<'_>> {
                use $crate::sim::params::ParamValue;
                match name {
                    $( stringify!($name) => Some(self.$name.field_mut()), )+
                    _ => None,
                }
            }

            /// The field `name`'s value as text (as the README writes it).
            pub fn field_text(&self, name: &str) -> Option<String> {
                use $crate::sim::params::ParamValue;
                match name {
                    $( stringify!($name) => Some(self.$name.text()), )+
                    _ => None,
                }
            }

            /// The field `name`'s value as text that `set` reads back to the same bits.
            pub fn field_exact_text(&self, name: &str) -> Option<String> {
                use $crate::sim::params::ParamValue;
                match name {
                    $( stringify!($name) => Some(self.$name.exact_text()), )+
                    _ => None,
                }
            }

            /// The field `name`'s accepted range as text, if it has one.
            pub fn range_text(name: &str) -> Option<String> {
                match name {
                    $( stringify!($name) => {
                        optional!($( $crate::sim::params::range_text(&$range) )?)
                    } )+
                    _ => None,
                }
            }

            /// Whether going from `self` to `other` needs the cloth rebuilt: a
            /// [`Group::Mesh`](crate::sim::params::Group::Mesh) field changed.
            pub fn needs_rebuild(&self, other: &$Struct) -> bool {
                use $crate::sim::params::Group;
                false $( || (Group::$group == Group::Mesh && self.$name != other.$name) )+
            }
        }
    };
}
