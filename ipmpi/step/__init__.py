"""The IP step (METHOD.md section 3): pure @njit kernels on arrays, no MPI.

Local node arrays cover the global nodes ``cz0 - G .. cz1 + G`` along z (and the
same along r) for a rank owning cells ``cz0 .. cz1 - 1``: ``G`` ghost nodes
beyond the owned ones, enough for the classification and the stencils of
every node the rank's particles touch.
"""
G = 5  # ghost width: footprint reach (2) + classes (1) + stencil (1) + compatible force (1); 3 let a 3-rank Noh run drift by 1e-6
# (numba freezes G into the cached kernels of nodes.py: after changing G, delete ipmpi/**/__pycache__/*.nb?)

# node classes (seed Fig. 3.3)
VACUUM, INTERIOR, CONTACT, FREE = 0, 1, 2, 3
# node value slots: pressure, velocity, mass-averaged specific kinetic energy, density, material set
N_PT, N_U, N_V, N_K, N_RHO, N_MASK = range(6)
N_NODE = 6
# accumulator slots (particle -> grid sums), reused for the node derivatives
A_W, A_WPT, A_WM, A_WMU, A_WMV, A_WMK, A_WVOL = range(7)
D_DPTDZ, D_DPTDR, D_DUDZ, D_DVDR, D_V1, D_U1, D_HOOP = range(7)
N_ACC = 7
