//! `variables!`: one line per variable gives both the declaration table (for the
//! modelDescription) and a typed handle per variable (for the model's reads and
//! writes), so the two cannot drift apart.

/// Declares an enum of variable handles and its [`model_description::VarDecl`] table.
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
/// argument; the name is the handle's identifier. Handles convert into value
/// references (`u32`) equal to their position, which is how
/// `ModelInfo::new` numbers the table.
#[macro_export]
macro_rules! variables {
    (
        $(#[$meta:meta])*
        $vis:vis enum $enum:ident {
            $( $name:ident = $ctor:ident ( $($arg:expr),* $(,)? ) $( . $method:ident ( $($marg:expr),* ) )* ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[allow(non_camel_case_types)]
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[repr(u32)]
        $vis enum $enum { $($name),* }

        impl ::std::convert::From<$enum> for u32 {
            fn from(v: $enum) -> u32 {
                v as u32
            }
        }

        impl $enum {
            /// Every handle, in declaration order.
            pub const ALL: &'static [$enum] = &[$($enum::$name),*];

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
                for v in Self::ALL {
                    let at = info.variables.get(u32::from(*v) as usize).map(|d| d.name);
                    if at != Some(v.name()) {
                        return Err(format!("handle {} sits at {:?} in the declaration", v.name(), at));
                    }
                }
                Ok(())
            }

            /// The variable's FMI name.
            pub fn name(self) -> &'static str {
                match self { $( $enum::$name => stringify!($name) ),* }
            }
        }
    };
}
