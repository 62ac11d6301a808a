"""What `ipmpi DECK --check` prints: the resolved set-up, the fields, the decomposition and the memory estimate."""


def describe_setup(setup, dims, size):
    lines = [f"deck        {setup.source}" + (f"  ({setup.title})" if setup.title else ""),
             f"geometry    {'axisymmetric (mass and totals per radian)' if setup.axi else 'planar'}",
             f"grid        {setup.nz} x {setup.nr} cells of h = {setup.h:g} over "
             f"[{setup.lo[0]:g}, {setup.hi[0]:g}] x [{setup.lo[1]:g}, {setup.hi[1]:g}]",
             "boundaries  " + ", ".join(f"{k} {('wall', 'outflow', 'axis')[v]}" for k, v in setup.bc.items())]
    total = 0
    per_mat = {}
    for k, reg in enumerate(setup.deck.regions):
        n = int(setup.region_cells[k]) * reg.ppc[0] * reg.ppc[1]
        per_mat[reg.material] = per_mat.get(reg.material, 0) + n
        total += n
    lines.append("particles   " + ", ".join(f"{m}: {n}" for m, n in per_mat.items()) + f"  (total {total})")
    num = setup.deck.numerics
    lines.append(f"numerics    cfl {num.cfl:g}, viscosity B {num.viscosity:g} (quadratic {num.viscosity2:g}), "
                 f"smooth every {num.smooth_every} steps, "
                 + (f"compatible force (theta {num.theta:g})" if num.force == "compatible" else "seed force")
                 + (f", split past {num.split_area:g} cells ({num.split_generations} generations)"
                    if num.split_area > 0 else ""))
    lines.append(f"run         t_end {setup.t_end:g}, {setup.deck.run.snapshots} snapshots, output {setup.output}")
    r, g = setup.deck.run, setup.deck.grid
    every = [f"every t = {r.checkpoint_every:g}"] if r.checkpoint_every > 0 else []
    every += [f"every {r.checkpoint_every_steps} steps"] if r.checkpoint_every_steps > 0 else []
    lines.append("checkpoints " + (" and ".join(every) + f", the newest {r.keep_checkpoints} kept" if every else
                                   "only on --walltime, SIGTERM or SIGUSR1") +
                 "; load balance " + (f"when max/mean particles > {g.balance_factor:g} (checked every "
                                      f"{g.balance_every} steps)" if g.balance_every > 0 and size > 1 else "off"))
    from .schemes import SCHEMES
    from .step import G
    scheme = SCHEMES[num.force]
    nodes = (setup.nz // dims[0] + 1 + 2 * G) * (setup.nr // dims[1] + 1 + 2 * G)
    # bytes: the particle arrays of the layout (fields.py; grown by 5% and 64 slots), the node arrays
    # (accumulators, node values, materials mask, classes, the second mask)
    per_rank = (total / size * 1.05 + 64) * setup.layout.bytes_per_particle() + nodes * (8 * (scheme.acc_slots + scheme.node_slots) + 9)
    lines.append("fields      " + ", ".join(setup.layout.names))
    lines.append(f"ranks       {dims[0]} x {dims[1]} = {size}; memory about {per_rank / 2**20:.1f} MiB per rank")
    return "\n".join(lines)
