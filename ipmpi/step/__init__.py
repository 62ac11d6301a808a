"""The IP step (METHOD.md section 3): pure @njit kernels on arrays, no MPI.

Local node arrays cover the global nodes ``cz0 - G .. cz1 + G`` along z (and the
same along r) for a rank owning cells ``cz0 .. cz1 - 1``: ``G`` ghost nodes
beyond the owned ones, enough for the classification and the stencils of
every node the rank's particles touch.
"""
G = 5  # ghost width: footprint reach (2) + classes (1) + stencil (1) + compatible force (1); 3 let a 3-rank Noh run drift by 1e-6
# (the normals of step/normals.py reach 3 nodes, classes + raw normal + average: right to G - 3 = 2 ghost nodes)
# (numba freezes G into the cached kernels of nodes.py: after changing G, delete ipmpi/**/__pycache__/*.nb?)

# node classes (seed Fig. 3.3)
VACUUM, INTERIOR, CONTACT, FREE = 0, 1, 2, 3
# node value slots, each meaning one thing in every scheme (snapshots write N_PT, N_U, N_V as grid/p, u, v):
#   N_PT  pressure sum w pt / sum w (seed 3.1)        N_U, N_V  velocity, momentum / mass (METHOD.md 3)
#   N_K   mass-averaged specific kinetic energy       N_RHO     density sum w M / sum w V
#   N_MASK the set of materials (a bit each)
# and, in the compatible scheme's node arrays only (N_NODE_COMPATIBLE slots; the seed's pay nothing for them):
#   N_PV  pressure-volume sum w V pt (the compatible force's P, nodes.node_force)    N_M  node mass sum w M
N_PT, N_U, N_V, N_K, N_RHO, N_MASK, N_PV, N_M = range(8)
N_NODE = 6
N_NODE_COMPATIBLE = 8
# and, in the node arrays of runs with normals only (Simulation.normals: more than one material, or
# numerics.normals; step/normals.py), after the compatible slots (unused by the seed scheme's runs):
#   N_NZ, N_NR  the unit normal at free and contact nodes (0 elsewhere; seed section 4, METHOD.md 6)
#   N_MMAT + m  the node mass sum w M of material m's particles, one slot per material of the deck
N_NZ, N_NR, N_MMAT = 8, 9, 10
# accumulator slots (particle -> grid sums), reused for the node derivatives
# (A_WPV, the pressure-volume sum, is in the compatible scheme's arrays only: N_ACC_COMPATIBLE slots)
A_W, A_WPT, A_WM, A_WMU, A_WMV, A_WMK, A_WVOL, A_WPV = range(8)
D_DPTDZ, D_DPTDR, D_DUDZ, D_DVDR, D_V1, D_U1, D_HOOP = range(7)
N_ACC = 7
N_ACC_COMPATIBLE = 8
# runs with normals add one accumulator per material of the deck after the scheme's acc_slots: the
# per-material mass sums sum w M (normals.deposit_material_mass)


# the kernels' small argument arrays (Simulation builds them):
# geo = [z0, r0, h, z_hi, r_hi, alpha] (float), ints = [nz, nr, oz, or] (the global node index of local node 0),
# bc = [z_lo, z_hi, r_lo, r_hi] (a boundary's kind per side)
GEO_Z0, GEO_R0, GEO_H, GEO_ZHI, GEO_RHI, GEO_ALPHA = range(6)
# shp: None in a run without particle shapes (the kernels are compiled without their code), else
# (l_row, eta), a tuple: the row of lz (lr follows it) and the virtual particles' threshold (step/footprint.py)
SHP_LROW, SHP_ETA = 0, 1
INT_NZ, INT_NR, INT_OZ, INT_OR = range(4)
SIDE_ZLO, SIDE_ZHI, SIDE_RLO, SIDE_RHI = range(4)
