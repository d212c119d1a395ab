"""The composed system's Jacobian ``∂f/∂x``, assembled by the chain rule through the connections.

Each block gives (optionally) a compiled Jacobian kernel with the block-kernel form

    jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu)     the block's ∂f/∂x, ∂f/∂u, ∂h/∂x, ∂h/∂u into the
                                                        zeroed dense matrices (nx, nx), (nx, nu), (ny, nx), (ny, nu)

(``y``: the block's outputs at the same point, as for ``rhs``; the composition passes views, not arrays of their own:
``dfdx`` and ``dydx`` are the block's places in ``J`` and ``D`` below, ``dfdu`` and ``dydu`` rows of one zeroed
scratch, so a kernel must not assume contiguous arrays); a block without one is differentiated locally by
central differences of its own ``outputs``/``rhs`` kernels (steps ``max(1e-6 |x_j|, atol_j)`` on a state,
``1e-6 |u_j| + 1e-9`` on an input). The composition then follows the evaluation order of
:mod:`~swashplate.systems.compose`: ``D = dw/dx`` for every signal slot ``w`` (outputs and gathered inputs) —
a block's outputs ``D_y = ∂h/∂x (own columns) + ∂h/∂u · D_u``, an input row the row of the output feeding it,
an external input zero — and finally each block's rows ``J = ∂f/∂x (own columns) + ∂f/∂u · D_u``. The result is
dense with the structural zeros of :meth:`~swashplate.systems.compose.System.jacobian_sparsity` (the pump's is
an arrow: chambers couple only through the lines, the shaft angle and the swash angle).

:func:`jacobian_source` writes that as straight-line code into the composition's generated module (function
``jacobian(t, x, u, p, po) -> J``, the ``jac_kernel`` form of :class:`~swashplate.solve.ode_system.OdeSystem`,
and ``jacobian_into``, the same in place, which the compiled integrators call). The blocks write into views of the
system's matrices, not into four zeroed arrays each.
"""

from __future__ import annotations

from ..compile import compiled_only, kernel

__all__ = ["accumulate_product", "block_view", "accumulate_product_at", "copy_row", "copy_row_at",
           "jacobian_source", "FD_TEMPLATE", "SAMPLE_TEMPLATE",
           "JACOBIAN_FD_SOURCE"]


@compiled_only
def block_view(m, r0, r1, c0, c1):
    """``m[r0:r1, c0:c1]``. A function, not the slice written out: the generated Jacobian of mechanism + pump
    compiles in 3.7 s instead of 4.8 with its ~80 views as calls (numba lowers every slice in full), and runs the
    same (LLVM inlines it)."""
    return m[r0:r1, c0:c1]


@kernel
def copy_row(d, dst, src):
    """``d[dst, :] = d[src, :]``, as an element loop: numba's slice assignment compiles a formatted shape-error path
    at every use."""
    for c in range(d.shape[1]):
        d[dst, c] = d[src, c]


@kernel
def accumulate_product(dst, r0, m, d, i0):
    """``dst[r0 + i, :] += Σ_j m[i, j] d[i0 + j, :]`` (skipping zero entries of the small block matrix ``m``)."""
    nc = dst.shape[1]
    for i in range(m.shape[0]):
        for j in range(m.shape[1]):
            mij = m[i, j]
            if mij != 0.0:
                for c in range(nc):
                    dst[r0 + i, c] += mij * d[i0 + j, c]


@kernel
def copy_row_at(d, dst, src, cols):
    """``d[dst, cols] = d[src, cols]``: :func:`copy_row` on the columns that can be nonzero (the generated modules,
    whose column lists are constants; the run-time composition keeps the dense twins, whose plain loops vectorise:
    its Jacobian through these with every column is slower on the pump)."""
    for q in range(cols.shape[0]):
        c = cols[q]
        d[dst, c] = d[src, c]


@kernel
def accumulate_product_at(dst, r0, m, d, i0, cols):
    """:func:`accumulate_product` on the columns ``cols`` alone (the others of ``d``'s rows are structural zeros)."""
    for i in range(m.shape[0]):
        for j in range(m.shape[1]):
            mij = m[i, j]
            if mij != 0.0:
                for q in range(cols.shape[0]):
                    c = cols[q]
                    dst[r0 + i, c] += mij * d[i0 + j, c]


#: Block-local central differences of a block's kernels, as source: ``{fn}`` the function's name, ``{kind}`` a
#: leading argument (``""``, or ``"kind, "`` for the run-time composition's dispatch), ``{fo}`` the output kernel,
#: ``{rhs_p}`` / ``{rhs_m}`` the rhs calls at the two points (empty for a block without states).
FD_TEMPLATE = '''

@njit(cache=True)
def {fn}({kind}t, x, u, p, y, A, B, C, E, atol):
    """Central differences of {name}'s kernels (it gives no Jacobian)."""
    nx = x.shape[0]
    nu = u.shape[0]
    ny = y.shape[0]
    xx = x.copy()
    uu = u.copy()
    yp = np.empty(ny)
    ym = np.empty(ny)
    fp = np.empty(nx)
    fm = np.empty(nx)
    for j in range(nx + nu):
        if j < nx:
            h = max(1e-6 * abs(x[j]), atol[j])
            xx[j] = x[j] + h
        else:
            h = 1e-6 * abs(u[j - nx]) + 1e-9
            uu[j - nx] = u[j - nx] + h
        {fo}({kind}t, xx, uu, p, yp){rhs_p}
        if j < nx:
            xx[j] = x[j] - h
        else:
            uu[j - nx] = u[j - nx] - h
        {fo}({kind}t, xx, uu, p, ym){rhs_m}
        if j < nx:
            xx[j] = x[j]
        else:
            uu[j - nx] = u[j - nx]
        for i in range(ny):
            if j < nx:
                C[i, j] = (yp[i] - ym[i]) / (2.0 * h)
            else:
                E[i, j - nx] = (yp[i] - ym[i]) / (2.0 * h)
        for i in range(nx):
            if j < nx:
                A[i, j] = (fp[i] - fm[i]) / (2.0 * h)
            else:
                B[i, j - nx] = (fp[i] - fm[i]) / (2.0 * h)
'''


def jacobian_source(system, ref) -> str:
    """The generated ``jacobian_into`` and ``jacobian`` (and one ``_fdK`` per block without a Jacobian kernel) for
    ``system``;
    ``ref(fn, what)`` gives the import alias of a block kernel (compose's)."""
    ny = system.n_outputs
    xo, yo, io = system._xo, system._yo, system._io
    helpers, body, gathers_late = [], [], []
    # the state columns each block's input rows of D can be nonzero in (System.input_columns): the generated copies
    # and products run over those alone, a skipped term being exactly zero (the same J as over every column)
    cols_in = system.input_columns()
    consts = {}

    def cols(k):
        c = tuple(cols_in[k])
        if c not in consts:
            consts[c] = f"_COLS{len(consts)}"
        return consts[c]

    def gather(k):
        b = system.blocks[k]
        lines = []
        for j in range(len(b.spec.inputs)):
            s = system.input_slots[io[k] + j]
            if s >= 0:
                lines.append(f"    copy_row_at(D, _i({ny + io[k] + j}), _i({s}), {cols(k)})  # {b.name}.{b.spec.inputs[j].name}")
        return lines

    scratch = [0, 1]  # rows and columns of S, the zeroed scratch holding every block's B and E

    def local(k):
        b = system.blocks[k]
        sp = b.spec
        nx, nu, nyk = len(sp.states), len(sp.inputs), len(sp.outputs)
        i0 = ny + io[k]
        args = (f"t, x[{xo[k]}:{xo[k + 1]}], w[{i0}:{i0 + nu}], p[po[{k}]:po[{k + 1}]], w[{yo[k]}:{yo[k + 1]}], "
                f"A{k}, B{k}, C{k}, E{k}")
        # A and C are the block's own places in J and D (zero until the block writes them: nothing else does);
        # B and E rows of S. Views, no arrays allocated: the same numbers as accumulating zeroed blocks
        r = scratch[0]
        scratch[0] += nx + nyk
        scratch[1] = max(scratch[1], nu)
        def view(m, r0, r1, c0, c1):
            return f"block_view({m}, _i({r0}), _i({r1}), _i({c0}), _i({c1}))"

        lines = [f"    A{k} = {view('J', xo[k], xo[k + 1], xo[k], xo[k + 1])}", f"    B{k} = {view('S', r, r + nx, 0, nu)}",
                 f"    C{k} = {view('D', yo[k], yo[k] + nyk, xo[k], xo[k + 1])}",
                 f"    E{k} = {view('S', r + nx, r + nx + nyk, 0, nu)}"]
        jk = getattr(sp, "jacobian_kernel", None)
        if jk is not None:
            lines.append(f"    {ref(jk, f'{sp.kind}.jacobian_kernel')}({args})  # {b.name}: analytic")
        else:
            fo = ref(sp.output_kernel, f"{sp.kind}.output_kernel")
            if sp.rhs_kernel is not None:
                fr = ref(sp.rhs_kernel, f"{sp.kind}.rhs_kernel")
                rhs_p, rhs_m = f"\n        {fr}(t, xx, uu, p, yp, fp)", f"\n        {fr}(t, xx, uu, p, ym, fm)"
            else:
                rhs_p = rhs_m = ""
            helpers.append(FD_TEMPLATE.format(fn=f"_fd{k}", kind="", name=f"block {b.name}", fo=fo, rhs_p=rhs_p,
                                              rhs_m=rhs_m))
            lines.append(f"    _fd{k}({args}, ATOL_ARR[{xo[k]}:{xo[k + 1]}])  # {b.name}: central differences")
        # outputs through the inputs (feedthrough blocks only); the own state columns are C, in place
        if sp.feedthrough and nu:
            lines.append(f"    accumulate_product_at(D, _i({yo[k]}), E{k}, D, _i({i0}), {cols(k)})")
        return lines

    for k in system._order:
        sp = system.blocks[k].spec
        if not sp.states and not sp.feedthrough:
            continue  # a source: its outputs depend on t alone, their rows of D stay zero
        if sp.feedthrough:
            body += gather(k)
        body += local(k)
    for k in system._order:
        if not system.blocks[k].spec.feedthrough:
            gathers_late += gather(k)
    body += gathers_late
    for k, b in enumerate(system.blocks):
        nx, nu = len(b.spec.states), len(b.spec.inputs)
        if not nx:
            continue
        if nu:  # A is in J already
            body.append(f"    accumulate_product_at(J, _i({xo[k]}), B{k}, D, _i({ny + io[k]}), {cols(k)})")
    lines = "\n".join(body) or "    pass"
    tables = "".join(f"{name} = np.array({list(c)}, dtype=np.int64)\n" for c, name in consts.items())
    return "".join(helpers) + f'''

ATOL_ARR = np.array(ATOL + (0.0,))
{tables}
_i = np.int64  # row and column offsets as int64, not as literals: numba compiles a helper once per literal value


@compiled_only
def chain_rule(t, x, u, p, po, w, J):
    """J = d rhs / dx by the chain rule through the connections (swashplate.systems.jacobian), at the outputs in
    the signal scratch w. Apart from jacobian_into, which calls outputs: it compiles without them."""
    D = np.zeros((NW, NX))
    S = np.zeros(({scratch[0]}, {scratch[1]}))
    for i in range(NX):
        for j in range(NX):
            J[i, j] = 0.0
{lines}


@njit(cache=True)
def jacobian_into(t, x, u, p, po, w, have_w, J):
    """J = d rhs / dx (chain_rule); w: the signal scratch, holding the outputs at (t, x) already if have_w."""
    if not have_w:
        outputs(t, x, u, p, po, w)
    chain_rule(t, x, u, p, po, w, J)


@njit(cache=True)
def jacobian(t, x, u, p, po):
    """d rhs / dx (jacobian_into, in a new array)."""
    J = np.empty((NX, NX))
    jacobian_into(t, x, u, p, po, np.empty(NW), False, J)
    return J
'''


#: The generated modules' ``sample`` (every output at sampled states), as source: ``{sizes}`` a line binding ``nx``,
#: ``ny``, ``nw`` (constants of a generated module, or read from ``po`` by the run-time composition).
SAMPLE_TEMPLATE = '''
@njit(cache=True)
def sample(ts, xs, u, p, po):
    {sizes}
    n = ts.shape[0]
    res = np.empty((ny, n))
    w = np.empty(nw)
    x = np.empty(nx)
    for k in range(n):
        for i in range(nx):
            x[i] = xs[i, k]
        outputs(ts[k], x, u, p, po, w)
        for i in range(ny):
            res[i, k] = w[i]
    return res
'''


#: The generated modules' ``jacobian_fd`` (forward differences of ``rhs``), as source: the sizes and the absolute
#: tolerances read from the kernels' arguments (``po`` ends with the block count, ``p[po[n_blocks]:]`` holds the
#: atol), so the generated modules and the run-time composition share it.
JACOBIAN_FD_SOURCE = '''
@njit(cache=True)
def jacobian_fd(t, x, u, p, po):
    """Forward-difference d rhs / dx, step h_j = max(1e-7 |x_j|, 0.1 atol_j), in one compiled call."""
    nb = po[po.shape[0] - 1]
    nx = x.shape[0]
    a0 = po[nb]
    f0 = rhs(t, x, u, p, po)
    jac = np.empty((nx, nx))
    xx = x.copy()
    for j in range(nx):
        h = max(1e-7 * abs(x[j]), 0.1 * p[a0 + j])
        xx[j] = x[j] + h
        f1 = rhs(t, xx, u, p, po)
        for i in range(nx):
            jac[i, j] = (f1[i] - f0[i]) / h
        xx[j] = x[j]
    return jac
'''
