//! Building fixed-size matrices in `const` context.
//!
//! nalgebra stores matrices column-major (`ArrayStorage([[T; R]; C])`). Generated code
//! writes each entry straight into that storage, `m_cols[j][i]` for row i and column j, and
//! wraps it with [`from_columns`], at no cost and in `const fn`.

use nalgebra::{ArrayStorage, SMatrix};

/// The matrix whose columns are `cols` (`cols[j][i]` is entry (i, j)): nalgebra's own
/// storage, so this is free.
pub const fn from_columns<T, const R: usize, const C: usize>(
    cols: [[T; R]; C],
) -> SMatrix<T, R, C> {
    SMatrix::from_array_storage(ArrayStorage(cols))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entry_i_j_is_column_j_row_i() {
        const M: SMatrix<f64, 2, 3> = from_columns([[1.0, 4.0], [2.0, 5.0], [3.0, 6.0]]);
        assert_eq!(M[(0, 2)], 3.0);
        assert_eq!(M[(1, 0)], 4.0);
        let empty: SMatrix<f32, 0, 12> = from_columns([[]; 12]);
        assert_eq!(empty.shape(), (0, 12));
    }
}
