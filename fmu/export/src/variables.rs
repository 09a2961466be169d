//! Variables are declared once, with the `fmu_variables!` macro. The declaration yields the
//! plain Rust struct the model computes with, the value references, the get/set dispatch the
//! FFI layer uses, and the metadata `modelDescription.xml` is written from — so the XML and
//! the code cannot drift apart.

// The schema's types: causality, variability and base type, as the XML spells them.
pub use fmi_model_description::{BaseType as VarType, Causality, Variability};

/// One declared variable. The value reference is its position in the declaration list.
#[derive(Clone, Copy, Debug)]
pub struct VariableDecl {
    pub name: &'static str,
    pub value_reference: u32,
    pub causality: Causality,
    /// `fixed` or `tunable` for parameters; `continuous` for Reals, `discrete` for the others.
    pub variability: Variability,
    pub var_type: VarType,
    /// SI unit of a Real (see `units`); empty for other types.
    pub unit: &'static str,
    pub description: &'static str,
    /// For outputs: the inputs this output depends on directly (feedthrough), by name.
    pub depends_on: &'static [&'static str],
}

impl VariableDecl {
    /// Parameters and inputs carry start values the host may override.
    pub fn has_exact_start(&self) -> bool {
        matches!(self.causality, Causality::Parameter | Causality::Input)
    }
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for f64 {}
    impl Sealed for i32 {}
    impl Sealed for bool {}
    impl Sealed for String {}
}

/// A value a declared variable can hold: f64 (Real), i32 (Integer), bool (Boolean), String.
/// Sealed: a Real is always an `f64`, which `Variables::real_offsets` relies on.
pub trait VarValue: sealed::Sealed {
    const TYPE: VarType;
    fn get_real(&self) -> Option<f64> {
        None
    }
    fn set_real(&mut self, _v: f64) -> bool {
        false
    }
    fn get_integer(&self) -> Option<i32> {
        None
    }
    fn set_integer(&mut self, _v: i32) -> bool {
        false
    }
    fn get_boolean(&self) -> Option<bool> {
        None
    }
    fn set_boolean(&mut self, _v: bool) -> bool {
        false
    }
    fn get_string(&self) -> Option<&str> {
        None
    }
    fn set_string(&mut self, _v: &str) -> bool {
        false
    }
    /// NaN and infinities are not values a physical variable can take.
    fn is_finite(&self) -> bool {
        true
    }
    /// The start value as the XML attribute text.
    fn start_text(&self) -> String;
}

impl VarValue for f64 {
    const TYPE: VarType = VarType::Real;
    fn get_real(&self) -> Option<f64> {
        Some(*self)
    }
    fn set_real(&mut self, v: f64) -> bool {
        *self = v;
        true
    }
    fn is_finite(&self) -> bool {
        f64::is_finite(*self)
    }
    fn start_text(&self) -> String {
        // Rust's shortest round-trip formatting, never locale-dependent.
        format!("{self:?}")
    }
}

impl VarValue for i32 {
    const TYPE: VarType = VarType::Integer;
    fn get_integer(&self) -> Option<i32> {
        Some(*self)
    }
    fn set_integer(&mut self, v: i32) -> bool {
        *self = v;
        true
    }
    fn start_text(&self) -> String {
        self.to_string()
    }
}

impl VarValue for bool {
    const TYPE: VarType = VarType::Boolean;
    fn get_boolean(&self) -> Option<bool> {
        Some(*self)
    }
    fn set_boolean(&mut self, v: bool) -> bool {
        *self = v;
        true
    }
    fn start_text(&self) -> String {
        self.to_string()
    }
}

impl VarValue for String {
    const TYPE: VarType = VarType::String;
    fn get_string(&self) -> Option<&str> {
        Some(self)
    }
    fn set_string(&mut self, v: &str) -> bool {
        v.clone_into(self);
        true
    }
    fn start_text(&self) -> String {
        self.clone()
    }
}

/// `real_offsets` entry of a variable that is not a Real.
pub const NOT_REAL: u32 = u32::MAX;

/// What the macro implements for a variables struct.
///
/// # Safety
/// `real_offsets()` has one entry per declaration: for a Real, the byte offset of its `f64`
/// field in `Self` (`core::mem::offset_of!`), otherwise `NOT_REAL`. `step_input_offsets()` has
/// the same entries for the Reals a host may set between steps (inputs and tunable parameters)
/// and `NOT_REAL` for all others. The FFI layer reads and writes Reals through these offsets.
/// Implement it with `fmu_variables!`, never by hand.
pub unsafe trait Variables: Clone + Default + Send + 'static {
    fn declarations() -> &'static [VariableDecl];
    /// Byte offsets of the Real fields, by value reference (see the safety contract).
    fn real_offsets() -> &'static [u32];
    /// `real_offsets`, restricted to the Reals settable in Step Mode (fmi2SetReal's hot path).
    fn step_input_offsets() -> &'static [u32];
    /// Start values as XML text, in declaration order.
    fn start_texts(&self) -> Vec<String>;
    fn get_real(&self, vr: u32) -> Option<f64>;
    fn set_real(&mut self, vr: u32, v: f64) -> bool;
    fn get_integer(&self, vr: u32) -> Option<i32>;
    fn set_integer(&mut self, vr: u32, v: i32) -> bool;
    fn get_boolean(&self, vr: u32) -> Option<bool>;
    fn set_boolean(&mut self, vr: u32, v: bool) -> bool;
    fn get_string(&self, vr: u32) -> Option<&str>;
    fn set_string(&mut self, vr: u32, v: &str) -> bool;
    /// The first variable of this causality whose value is NaN or infinite.
    fn first_non_finite(&self, causality: Causality) -> Option<&'static str>;

    #[inline]
    fn declaration(vr: u32) -> Option<&'static VariableDecl> {
        Self::declarations().get(vr as usize)
    }
}

/// Position of `name` in `names`, at compile time: the value reference of a declared variable.
pub const fn index_of(names: &[&str], name: &str) -> u32 {
    let mut i = 0;
    while i < names.len() {
        let candidate = names[i].as_bytes();
        let wanted = name.as_bytes();
        if candidate.len() == wanted.len() {
            let mut j = 0;
            while j < wanted.len() && candidate[j] == wanted[j] {
                j += 1;
            }
            if j == wanted.len() {
                return i as u32;
            }
        }
        i += 1;
    }
    panic!("undeclared variable")
}

#[doc(hidden)]
#[macro_export]
macro_rules! __causality {
    (parameter) => {
        $crate::Causality::Parameter
    };
    (tunable) => {
        $crate::Causality::Parameter
    };
    (input) => {
        $crate::Causality::Input
    };
    (output) => {
        $crate::Causality::Output
    };
    (local) => {
        $crate::Causality::Local
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __variability {
    (parameter, $vty:ty) => {
        $crate::Variability::Fixed
    };
    (tunable, $vty:ty) => {
        $crate::Variability::Tunable
    };
    ($kind:ident, $vty:ty) => {
        if matches!(<$vty as $crate::VarValue>::TYPE, $crate::VarType::Real) {
            $crate::Variability::Continuous
        } else {
            $crate::Variability::Discrete
        }
    };
}

/// The byte offset of field `name` if it is a Real and `keep` holds, else `NOT_REAL`.
#[doc(hidden)]
#[macro_export]
macro_rules! __real_offset {
    ($ty:ident, $name:ident, $vty:ty, $keep:expr) => {
        if matches!(<$vty as $crate::VarValue>::TYPE, $crate::VarType::Real) && $keep {
            ::core::mem::offset_of!($ty, $name) as u32
        } else {
            $crate::variables::NOT_REAL
        }
    };
}

/// Declares a model's variables once. Each line is
/// `KIND name: TYPE = start, "unit", "description" [, depends(input, ...)];`
/// with KIND one of `parameter`, `tunable`, `input`, `output`, `local`, TYPE one of
/// `f64`, `i32`, `bool`, `String`, and unit "" for non-Real types. The value reference of a
/// variable is its position in the list; `Struct::name` is that value reference as a constant.
#[macro_export]
macro_rules! fmu_variables {
    (
        $(#[$meta:meta])*
        pub struct $ty:ident {
            $( $kind:ident $name:ident : $vty:ty = $start:expr, $unit:literal, $desc:literal
               $(, depends( $($dep:ident),* ))? ; )*
        }
    ) => {
        $(#[$meta])*
        #[allow(non_snake_case)]
        #[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        pub struct $ty {
            $( #[doc = $desc] pub $name: $vty, )*
        }

        impl Default for $ty {
            fn default() -> Self {
                Self { $( $name: $start.into(), )* }
            }
        }

        #[allow(non_upper_case_globals, dead_code)]
        impl $ty {
            const NAMES: &'static [&'static str] = &[$( stringify!($name) ),*];
            $( pub const $name: u32 = $crate::index_of(Self::NAMES, stringify!($name)); )*
        }

        // SAFETY: the offsets are offset_of! of each f64 field, NOT_REAL for the others.
        #[allow(non_snake_case)]
        unsafe impl $crate::Variables for $ty {
            #[inline]
            fn real_offsets() -> &'static [u32] {
                const OFFSETS: &[u32] = &[$( $crate::__real_offset!($ty, $name, $vty, true) ),*];
                OFFSETS
            }
            #[inline]
            fn step_input_offsets() -> &'static [u32] {
                const OFFSETS: &[u32] = &[$( $crate::__real_offset!($ty, $name, $vty,
                    matches!(($crate::__causality!($kind), $crate::__variability!($kind, $vty)),
                        ($crate::Causality::Input, _) | (_, $crate::Variability::Tunable))
                ) ),*];
                OFFSETS
            }
            #[inline]
            fn declarations() -> &'static [$crate::VariableDecl] {
                const DECLS: &[$crate::VariableDecl] = &[$(
                    $crate::VariableDecl {
                        name: stringify!($name),
                        value_reference: $crate::index_of($ty::NAMES, stringify!($name)),
                        causality: $crate::__causality!($kind),
                        variability: $crate::__variability!($kind, $vty),
                        var_type: <$vty as $crate::VarValue>::TYPE,
                        unit: $unit,
                        description: $desc,
                        depends_on: &[$($( stringify!($dep) ),*)?],
                    }
                ),*];
                DECLS
            }
            fn start_texts(&self) -> Vec<String> {
                vec![$( $crate::VarValue::start_text(&self.$name) ),*]
            }
            #[inline]
            fn get_real(&self, vr: u32) -> Option<f64> {
                match vr { $( Self::$name => $crate::VarValue::get_real(&self.$name), )* _ => None }
            }
            #[inline]
            fn set_real(&mut self, vr: u32, v: f64) -> bool {
                match vr { $( Self::$name => $crate::VarValue::set_real(&mut self.$name, v), )* _ => false }
            }
            #[inline]
            fn get_integer(&self, vr: u32) -> Option<i32> {
                match vr { $( Self::$name => $crate::VarValue::get_integer(&self.$name), )* _ => None }
            }
            #[inline]
            fn set_integer(&mut self, vr: u32, v: i32) -> bool {
                match vr { $( Self::$name => $crate::VarValue::set_integer(&mut self.$name, v), )* _ => false }
            }
            #[inline]
            fn get_boolean(&self, vr: u32) -> Option<bool> {
                match vr { $( Self::$name => $crate::VarValue::get_boolean(&self.$name), )* _ => None }
            }
            #[inline]
            fn set_boolean(&mut self, vr: u32, v: bool) -> bool {
                match vr { $( Self::$name => $crate::VarValue::set_boolean(&mut self.$name, v), )* _ => false }
            }
            #[inline]
            fn get_string(&self, vr: u32) -> Option<&str> {
                match vr { $( Self::$name => $crate::VarValue::get_string(&self.$name), )* _ => None }
            }
            #[inline]
            fn set_string(&mut self, vr: u32, v: &str) -> bool {
                match vr { $( Self::$name => $crate::VarValue::set_string(&mut self.$name, v), )* _ => false }
            }
            #[inline]
            fn first_non_finite(&self, causality: $crate::Causality) -> Option<&'static str> {
                $( if $crate::__causality!($kind) == causality && !$crate::VarValue::is_finite(&self.$name) {
                    return Some(stringify!($name));
                } )*
                None
            }
        }
    };
}
