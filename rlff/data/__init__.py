"""Data: demonstration files, experts, and the expert demonstrations rlff ships
(rlff/data/demos/<task>.npz). What is made from them for a discriminator lives in
rlff/failures/."""
