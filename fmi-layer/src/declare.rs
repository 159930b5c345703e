//! `variables!`: one line per variable gives both the declaration table (for the
//! modelDescription) and a typed handle per variable (for the model's reads and
//! writes), so the two cannot drift apart.

/// A handle on one variable of one type: its value reference, typed so that a
/// model cannot read or write it as another type ([`crate::Values::real`] takes a
/// [`RealVar`], and so on).
macro_rules! handle {
    ($(#[$meta:meta])* $name:ident) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub struct $name(u32);

        impl $name {
            /// The handle of value reference `vr` (the FMI layer's untyped side).
            pub const fn new(vr: u32) -> Self {
                Self(vr)
            }

            /// The value reference.
            pub const fn vr(self) -> u32 {
                self.0
            }
        }

        impl ::std::convert::From<u32> for $name {
            fn from(vr: u32) -> Self {
                Self(vr)
            }
        }

        impl ::std::convert::From<$name> for u32 {
            fn from(h: $name) -> u32 {
                h.0
            }
        }
    };
}

handle!(
    /// A Real variable.
    RealVar
);
handle!(
    /// An Integer variable.
    IntVar
);
handle!(
    /// A Boolean variable.
    BoolVar
);
handle!(
    /// A String variable.
    StrVar
);

/// The handle type of a `VarDecl` constructor (`input_real` gives [`RealVar`], ...).
#[doc(hidden)]
#[macro_export]
macro_rules! __handle_type {
    (input_real) => {
        $crate::declare::RealVar
    };
    (output_real) => {
        $crate::declare::RealVar
    };
    (parameter_real) => {
        $crate::declare::RealVar
    };
    (calculated_parameter_real) => {
        $crate::declare::RealVar
    };
    (derivative_real) => {
        $crate::declare::RealVar
    };
    (input_integer) => {
        $crate::declare::IntVar
    };
    (output_integer) => {
        $crate::declare::IntVar
    };
    (parameter_integer) => {
        $crate::declare::IntVar
    };
    (input_boolean) => {
        $crate::declare::BoolVar
    };
    (output_boolean) => {
        $crate::declare::BoolVar
    };
    (parameter_boolean) => {
        $crate::declare::BoolVar
    };
    (parameter_string) => {
        $crate::declare::StrVar
    };
}

/// Declares a namespace of typed variable handles and its
/// [`model_description::VarDecl`] table.
///
/// ```ignore
/// fmi_layer::variables! {
///     pub enum Var {
///         tau_R = input_real("N.m", 0.0, "Right wheel motor torque"),
///         x_c = output_real("m", "Base CM x").with_initial_deps(&["x_c0"]),
///     }
/// }
/// ```
/// Each right-hand side is a `VarDecl` builder call without its first (name)
/// argument; the name is the handle's identifier, and the constructor gives its
/// type: `Var::tau_R` is a [`RealVar`], an `..._integer` one an [`IntVar`], and so
/// on. A handle's value reference is its position, which is how `ModelInfo::new`
/// numbers the table. `Var` is a module (the arguments see the items of the
/// module that calls the macro).
///
/// An Integer read as a Real does not compile:
/// ```compile_fail
/// fmi_layer::variables! {
///     pub enum Var {
///         null_space = parameter_integer(2, "Null-space controller"),
///     }
/// }
/// let info = fmi_layer::model_description::ModelInfo::new("T", "t", Var::declarations());
/// let values = fmi_layer::Values::from_starts(&info);
/// let x: f64 = values.real(Var::null_space);
/// ```
/// while the same read with the right type does:
/// ```
/// fmi_layer::variables! {
///     pub enum Var {
///         null_space = parameter_integer(2, "Null-space controller"),
///         k = parameter_real("", 0.5, "A gain"),
///     }
/// }
/// let info = fmi_layer::model_description::ModelInfo::new("T", "t", Var::declarations());
/// Var::check_declaration(&info).unwrap();
/// let values = fmi_layer::Values::from_starts(&info);
/// assert_eq!(values.integer(Var::null_space), 2);
/// assert_eq!(values.real(Var::k), 0.5);
/// assert_eq!(u32::from(Var::k), 1);
/// ```
///
/// A table that continues another one (an FMU whose interface is another's plus
/// more) names the first value reference after the colon, so its handles number on
/// from there and the other table is reused, not copied:
/// ```
/// fmi_layer::variables! {
///     pub enum Base {
///         k = parameter_real("", 0.5, "A gain"),
///     }
/// }
/// fmi_layer::variables! {
///     pub enum More: Base::COUNT {
///         mu = parameter_real("", 2.0, "A friction coefficient"),
///     }
/// }
/// fn main() {
///     let mut decls = Base::declarations();
///     decls.extend(More::declarations());
///     let info = fmi_layer::model_description::ModelInfo::new("T", "t", decls);
///     More::check_declaration(&info).unwrap();
///     let values = fmi_layer::Values::from_starts(&info);
///     assert_eq!(u32::from(More::mu), 1);
///     assert_eq!(values.real(More::mu), 2.0);
///     assert_eq!(More::name(1u32), Some("mu"));
///     assert_eq!(More::name(0u32), None);
/// }
/// ```
#[macro_export]
macro_rules! variables {
    (
        $(#[$meta:meta])*
        $vis:vis enum $enum:ident $( : $first:path )? {
            $( $name:ident = $ctor:ident ( $($arg:expr),* $(,)? ) $( . $method:ident ( $($marg:expr),* ) )* ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[allow(non_snake_case, non_upper_case_globals, dead_code)]
        $vis mod $enum {
            #[allow(unused_imports)]
            use super::*;

            #[allow(non_camel_case_types, clippy::upper_case_acronyms)]
            #[repr(u32)]
            enum Index { $($name),* }

            /// The value reference of the table's first variable.
            pub const FIRST: u32 = 0 $( + $first )?;

            $( pub const $name: $crate::__handle_type!($ctor) =
                <$crate::__handle_type!($ctor)>::new(FIRST + Index::$name as u32); )*

            /// Every variable's name, in declaration (value reference) order.
            pub const NAMES: &[&str] = &[$(stringify!($name)),*];

            /// How many variables the table declares (the next table's `FIRST` is
            /// `FIRST + COUNT`).
            pub const COUNT: u32 = NAMES.len() as u32;

            /// The declaration table, in handle order.
            pub fn declarations() -> ::std::vec::Vec<$crate::model_description::VarDecl> {
                ::std::vec![
                    $( $crate::model_description::VarDecl::$ctor(stringify!($name), $($arg),*) $( .$method($($marg),*) )* ),*
                ]
            }

            /// Checks a whole declaration built from this table: valid, and every
            /// handle at its own position under its own name (FMU tests call this).
            pub fn check_declaration(info: &$crate::model_description::ModelInfo) -> ::std::result::Result<(), ::std::string::String> {
                info.validate().map_err(|e| e.join("; "))?;
                for (i, name) in NAMES.iter().enumerate() {
                    let at = info.variables.get(FIRST as usize + i).map(|d| d.name);
                    if at != Some(*name) {
                        return Err(format!("handle {name} sits at {at:?} in the declaration"));
                    }
                }
                Ok(())
            }

            /// The FMI name of value reference `vr` in this table.
            pub fn name(vr: impl Into<u32>) -> ::std::option::Option<&'static str> {
                let i = vr.into().checked_sub(FIRST)?;
                NAMES.get(i as usize).copied()
            }
        }
    };
}
