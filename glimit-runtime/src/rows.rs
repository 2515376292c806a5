//! Building fixed-size matrices from rows in `const` context: the one transpose helper.
//!
//! nalgebra stores matrices column-major (`ArrayStorage([[T; R]; C])`); generated code
//! writes its entries row by row, as the TM prints them, and converts here.

use nalgebra::{ArrayStorage, SMatrix};

macro_rules! from_rows {
    ($name:ident, $t:ty) => {
        /// The matrix whose rows are `rows` (`rows[i][j]` is entry (i, j)).
        pub const fn $name<const R: usize, const C: usize>(
            rows: [[$t; C]; R],
        ) -> SMatrix<$t, R, C> {
            let mut cols = [[0.0; R]; C];
            let mut i = 0;
            while i < R {
                let mut j = 0;
                while j < C {
                    cols[j][i] = rows[i][j];
                    j += 1;
                }
                i += 1;
            }
            SMatrix::from_array_storage(ArrayStorage(cols))
        }
    };
}

from_rows!(from_rows_f64, f64);
from_rows!(from_rows_f32, f32);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entry_i_j_is_row_i_column_j() {
        const M: SMatrix<f64, 2, 3> = from_rows_f64([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
        assert_eq!(M[(0, 2)], 3.0);
        assert_eq!(M[(1, 0)], 4.0);
        let empty: SMatrix<f32, 0, 12> = from_rows_f32([]);
        assert_eq!(empty.shape(), (0, 12));
    }
}
