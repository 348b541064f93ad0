//! Print the README's parameter table, made from the parameter declarations.
fn main() {
    print!("{}", drape::sim::params::markdown_table());
}
