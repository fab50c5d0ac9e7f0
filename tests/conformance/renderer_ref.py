#!/usr/bin/env python3
# A second, independent implementation of docs/renderer.md, written from the
# document: per-pixel edge functions instead of span DDAs, direct plane
# evaluation instead of stepping, Python integers.  It reads a JSON dump
# (model, keyframe, poses, parke_delaunay's warp triangulation to compare
# with its own, and the C renderer's output; tests/unit/test_render.c writes
# one) and reports how many samples differ.  Exit status 0 when none does.
# Usage: renderer_ref.py DUMP.json ...   (default settings; "body" in the dump: body mode, §8.5,
# its 4th and 5th numbers the neck offset; "knots": the body knots' offsets, x and y of each;
# "shade": the head's shading, §8.6)
import json, sys

def rsr(x, s): return (x + (1 << (s - 1))) >> s
def fdiv(n, d): return n // d
def cdiv(n, d): return -((-n) // d)
def rdiv(n, d): return (2 * n + d) // (2 * d)
def clamp(v, lo, hi): return lo if v < lo else hi if v > hi else v
def clip8(v): return clamp(v, 0, 255)

S = [843314857, -86699834, 2674041, -39273, 336, -2]
C = [1073741824, -331168970, 17023473, -350031, 3856, -26]
def sincos(a):
    a &= 0xffff; o = a >> 13; r = a & 8191
    t = 8192 - r if o & 1 else r
    if t == 8192: ps = pc = 759250125
    else:
        x = t << 17; x2 = rsr(x * x, 30)
        p = S[5]
        for k in range(4, -1, -1): p = S[k] + rsr(p * x2, 30)
        ps = rsr(p * x, 30)
        p = C[5]
        for k in range(4, -1, -1): p = C[k] + rsr(p * x2, 30)
        pc = p
    return [(ps, pc), (pc, ps), (pc, -ps), (ps, -pc), (-ps, -pc), (-pc, -ps), (-pc, ps), (-ps, pc)][o]

def rotation(yaw, pitch, roll):
    sy, cy = sincos(yaw); sp, cp = sincos(pitch); sr, cr = sincos(roll)
    rr = lambda x: rsr(x, 30)
    M = [[cy, 0, sy], [rr(sp * sy), cp, rr(-sp * cy)], [rr(-cp * sy), sp, rr(cp * cy)]]
    R = [[rr(cr * M[0][j] - sr * M[1][j]) for j in range(3)],
         [rr(sr * M[0][j] + cr * M[1][j]) for j in range(3)], M[2][:]]
    return R

L = 1 << 26
def deform(d, a):
    v = [[clamp(c, -L, L) for c in p] for p in d['verts']]
    A = clamp(a, d['umin'], d['umax'])
    if A:
        for (vi, dx, dy, dz) in d['disp']:
            for k, dd in enumerate((dx, dy, dz)):
                v[vi][k] = clamp(v[vi][k] + rsr(A * dd, 12), -L, L)
    return v

def project(v, pose, focal):
    yaw, pitch, roll, tx, ty, scale = pose
    R = rotation(yaw, pitch, roll); SL = 1 << 19; out = []
    if focal:
        d0 = clamp(rdiv(focal * 65536, scale), 1, 1 << 30)
    for p in v:
        q = [rsr(R[r][0] * p[0] + R[r][1] * p[1] + R[r][2] * p[2], 30) for r in range(3)]
        if not focal:
            X = clamp(rsr(tx * 65536 + scale * q[0], 28), -SL, SL)
            Y = clamp(rsr(ty * 65536 + scale * q[1], 28), -SL, SL)
        else:
            D = max(d0 + q[2], max(d0 >> 3, 1))
            X = clamp(rdiv(tx * D + focal * q[0], D * 4096), -SL, SL)
            Y = clamp(rdiv(ty * D + focal * q[1], D * 4096), -SL, SL)
        out.append((X, Y, q[2]))
    return out

# ---- Delaunay (§8.2): incremental, strict in-circle test; the conflict
# region is grown from where the point lies, which is what the Lawson flips
# of the document reach (Bowyer-Watson with ghost regions outside the hull).
def orient(a, b, c): return (b[0]-a[0])*(c[1]-a[1]) - (b[1]-a[1])*(c[0]-a[0])
def incircle(a, b, c, d):
    rows = [(p[0]-d[0], p[1]-d[1], (p[0]-d[0])**2 + (p[1]-d[1])**2) for p in (a, b, c)]
    (a1,a2,a3),(b1,b2,b3),(c1,c2,c3) = rows
    return a1*(b2*c3-b3*c2) - a2*(b1*c3-b3*c1) + a3*(b1*c2-b2*c1)

def delaunay(pts):
    n = len(pts)
    s0 = 0
    s1 = next((i for i in range(n) if pts[i] != pts[s0]), None)
    if s1 is None: return None
    s2 = next((i for i in range(n) if orient(pts[s0], pts[s1], pts[i]) != 0), None)
    if s2 is None: return None
    tris = {(s0, s1, s2) if orient(pts[s0], pts[s1], pts[s2]) > 0 else (s0, s2, s1)}
    inserted = {pts[s0], pts[s1], pts[s2]}
    for p in range(n):
        if p in (s0, s1, s2): continue
        P = pts[p]
        if P in inserted: continue
        inserted.add(P)
        edge_of = {}
        for t in tris:
            for k in range(3): edge_of[(t[k], t[(k+1)%3])] = t
        O = lambda e: orient(pts[e[0]], pts[e[1]], P)
        start = [t for t in tris if all(O((t[k], t[(k+1)%3])) >= 0 for k in range(3))]
        visible = []
        if not start:   # outside the hull
            visible = [e for e in edge_of if (e[1], e[0]) not in edge_of and O(e) < 0]
            start = [edge_of[e] for e in visible if incircle(*[pts[v] for v in edge_of[e]], P) > 0]
        bad, todo = set(), list(start)
        while todo:
            t = todo.pop()
            if t in bad: continue
            bad.add(t)
            for k in range(3):
                opp = (t[(k+1)%3], t[k])
                u = edge_of.get(opp)
                if u and u not in bad and incircle(*[pts[v] for v in u], P) > 0: todo.append(u)
        new = []
        for t in bad:
            for k in range(3):
                e = (t[k], t[(k+1)%3])
                u = edge_of.get((e[1], e[0]))
                if u in bad or O(e) <= 0: continue     # inside the cavity, or seen from outside / split
                new.append((e[0], e[1], p))
        for e in visible:
            if edge_of[e] not in bad: new.append((e[1], e[0], p))
        tris -= bad
        tris |= set(new)
    out = []
    for t in tris:
        k = t.index(min(t)); out.append(t[k:] + t[:k])
    return sorted(out)

def area2(x, y): return (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0])

def pixels(x, y, sub, cx0, cy0, cx1, cy1):
    """Pixels inside by the edge-function fill rule (brute force over the bbox)."""
    if any(abs(c) >= (1 << 20) for c in x + y) or area2(x, y) <= 0: return
    hf = 1 << (sub - 1); Sx = 1 << sub
    edges = []
    for i in range(3):
        j = (i + 1) % 3
        dx, dy = x[j] - x[i], y[j] - y[i]
        incl = (dy == 0 and dx > 0) or dy < 0
        edges.append((x[i], y[i], dx, dy, incl))
    X0 = max(cx0, (min(x) >> sub) - 1); X1 = min(cx1, (max(x) >> sub) + 2)
    Y0 = max(cy0, (min(y) >> sub) - 1); Y1 = min(cy1, (max(y) >> sub) + 2)
    for py in range(Y0, Y1):
        yc = Sx * py + hf
        for px in range(X0, X1):
            xc = Sx * px + hf
            ok = True
            for (ax, ay, dx, dy, incl) in edges:
                E = dx * (yc - ay) - dy * (xc - ax)
                if E < 0 or (E == 0 and not incl): ok = False; break
            if ok: yield px, py

def plane(x, y, sub, a, f):
    A2 = area2(x, y); hf = 1 << (sub - 1)
    Nx = (a[1] - a[0]) * (y[2] - y[0]) - (a[2] - a[0]) * (y[1] - y[0])
    Ny = (a[2] - a[0]) * (x[1] - x[0]) - (a[1] - a[0]) * (x[2] - x[0])
    G = 1 << 40
    gx = clamp(rdiv(Nx * (1 << (sub + f)), A2), -G, G)
    gy = clamp(rdiv(Ny * (1 << (sub + f)), A2), -G, G)
    base = a[0] * (1 << f) - rsr(gx * (x[0] - hf) + gy * (y[0] - hf), sub)
    return lambda px, py: base + gx * px + gy * py

def sample(T, tw, th, U, V):
    s = clamp(U - 32768, 0, (tw - 1) * 65536); r = clamp(V - 32768, 0, (th - 1) * 65536)
    i, j = s >> 16, r >> 16; fx, fy = (s >> 12) & 15, (r >> 12) & 15
    g = lambda a, b: T[min(b, th - 1) * tw + min(a, tw - 1)]
    A = g(i, j) * (16 - fx) + g(i + 1, j) * fx
    B = g(i, j + 1) * (16 - fx) + g(i + 1, j + 1) * fx
    return (A * (16 - fy) + B * fy + 128) >> 8

def main(fn):
    d = json.load(open(fn))
    W, H, focal = d['W'], d['H'], d['focal']; cw, ch = (W + 1) // 2, (H + 1) // 2
    K = [d['kY'], d['kU'], d['kV']]; dims = [(W, H), (cw, ch), (cw, ch)]
    tris = d['tris']; nv = len(d['verts'])
    tol = 1048576
    # keyframe
    key = project(deform(d, d['kau']), d['kp'], focal)
    kfront = [area2([key[t[k]][0] for k in range(3)], [key[t[k]][1] for k in range(3)]) > 0 for t in tris]
    EMPTY, OUT = 2**31 - 1, -2**31
    Dm = [EMPTY] * (W * H)
    for ti, t in enumerate(tris):
        if not kfront[ti]: continue
        x = [key[t[k]][0] for k in range(3)]; y = [key[t[k]][1] for k in range(3)]
        pz = plane(x, y, 4, [key[t[k]][2] for k in range(3)], 1)
        for px, py in pixels(x, y, 4, 0, 0, W, H):
            Dm[py * W + px] = min(Dm[py * W + px], clamp(pz(px, py), -2**30, 2**30))
    def Dmax(tx, ty):
        if tx < 0 or ty < 0 or tx >= W or ty >= H: return OUT
        vals = [Dm[j * W + i] for j in range(ty - 1, ty + 2) for i in range(tx - 1, tx + 2)
                if 0 <= i < W and 0 <= j < H and Dm[j * W + i] != EMPTY]
        return max(vals) if vals else OUT
    # fill colours
    col = [None] * nv
    incorner = set(v for ti, t in enumerate(tris) if kfront[ti] for v in t[:3])
    for v in range(nv):
        X, Y, z = key[v]
        if v in incorner and 0 <= X < 16 * W and 0 <= Y < 16 * H and 2 * z - 2 * tol <= Dmax(X >> 4, Y >> 4):
            col[v] = (sample(K[0], W, H, X << 12, Y << 12), sample(K[1], cw, ch, X << 11, Y << 11),
                      sample(K[2], cw, ch, X << 11, Y << 11))
    seeds = [c for c in col if c is not None]
    nb = [set() for _ in range(nv)]
    for t in tris:
        for k in range(3):
            nb[t[k]].add(t[(k + 1) % 3]); nb[t[k]].add(t[(k + 2) % 3])
    while True:
        prev = col[:]; changed = False
        for v in range(nv):
            if prev[v] is not None: continue
            ns = [prev[u] for u in sorted(nb[v]) if prev[u] is not None]
            if ns:
                n = len(ns); col[v] = tuple((sum(c[i] for c in ns) + n // 2) // n for i in range(3)); changed = True
        if not changed: break
    n = len(seeds)
    mean = tuple((sum(c[i] for c in seeds) + n // 2) // n for i in range(3)) if n else (128, 128, 128)
    col = [c if c is not None else mean for c in col]
    teeth = [d['verts'][v][2] for t in tris if t[3] == 3 for v in t[:3]]
    zt = min(teeth) if teeth else 0
    def corner(t, k):
        m = t[3]; v = t[k]
        if m == 4: return (40, 120, 150)
        if m == 2: return (170, 128, 128)
        if m == 3: return (max(140, 210 - 6 * ((d['verts'][v][2] - zt) >> 16)), 126, 130)
        return col[v]
    # warp control points
    nx, ny = 8, 6; WW, HH = 16 * W, 16 * H
    border = [(i * WW // nx, 0) for i in range(nx + 1)] + [(i * WW // nx, HH) for i in range(nx + 1)] + \
             [(0, j * HH // ny) for j in range(1, ny)] + [(WW, j * HH // ny) for j in range(1, ny)]
    ring = d['ring']; nr = len(ring)
    def centroid(P): return rdiv(sum(P[k][0] for k in ring), nr), rdiv(sum(P[k][1] for k in ring), nr)
    NT = 100 * 65536; ymax = max(d['verts'][k][1] for k in ring)
    def neck(P):
        # the ring's neck (model y > 100 mm) keeps the keyframe's rotation (§8.1)
        (Cx, Cy), (Kx, Ky) = centroid(P), centroid(key)
        sc, sk = d['p'][5], d['kp'][5]; out = {}
        for k in ring:
            vy = d['verts'][k][1]
            if vy <= NT: out[k] = P[k]; continue
            w = rdiv((ymax - vy) * 65536, ymax - NT)
            bx, by = Cx + rdiv((key[k][0] - Kx) * sc, sk), Cy + rdiv((key[k][1] - Ky) * sc, sk)
            out[k] = (bx + rsr((P[k][0] - bx) * w, 16), by + rsr((P[k][1] - by) * w, 16))
        return out
    def rings(P):
        Cx, Cy = centroid(P)
        inner, full = [], []
        for k in ring:
            dx, dy = P[k][0] - Cx, P[k][1] - Cy
            inner.append((clamp(Cx + rsr(dx * 98304, 16), -2**19, 2**19), clamp(Cy + rsr(dy * 98304, 16), -2**19, 2**19)))
            full.append((clamp(Cx + rsr(dx * 104858, 16), 0, WW), clamp(Cy + rsr(dy * 104858, 16), 0, HH)))
        return inner, full
    ki, kf = rings(key)
    wkey = border + ki + kf
    body = d.get('body')
    if body:
        # body mode (§8.5): a row of body points outside the outer ring
        bd, bs = (rsr(body[0], 12), rsr(body[1], 12)), 65536 + body[2]
        def M(v, axis):
            a = HH if axis else WW // 2
            return a + rsr((v - a) * bs, 16) + bd[axis]
        kd = [rsr(v, 12) for v in d.get('knots', [])]; nk = len(kd) // 2
        def F(x, axis):
            # the body knots' offset at keyframe column x, linear between the knots
            if not nk: return 0
            if x <= 0: return kd[axis]
            if x >= WW: return kd[2 * (nk - 1) + axis]
            j = x * (nk - 1) // WW
            x0, x1 = j * WW // (nk - 1), (j + 1) * WW // (nk - 1)
            a, b = kd[2 * j + axis], kd[2 * j + 2 + axis]
            return a + rdiv((x - x0) * (b - a), x1 - x0)
        def inside(P, x, y):
            c = False
            for i in range(len(P)):
                (ax, ay), (bx, by) = P[i - 1], P[i]
                if (ay > y) == (by > y): continue
                l, r = (x - ax) * (by - ay), (bx - ax) * (y - ay)
                if (l < r if by > ay else l > r): c = not c
            return c
        yrow = centroid(key)[1] + rsr((HH - centroid(key)[1]) * 220, 8)
        bodyk = [(i * WW // nx, yrow) for i in range(1, nx) if not inside(kf, i * WW // nx, yrow)]
        wkey = wkey + bodyk
    # frame
    cur = project(deform(d, d['au']), d['p'], focal)
    if body:
        # the head's neck follows the body: §8.1's rule on every vertex, the base moved by the
        # body and the neck offset
        (Cx, Cy), (Kx, Ky) = centroid(cur), centroid(key)
        sc, sk = d['p'][5], d['kp'][5]
        nd = body[3:5] if len(body) > 3 else (0, 0)   # the neck offset
        tx, ty = M(Kx, 0) - Kx + rsr(nd[0], 12), M(Ky, 1) - Ky + rsr(nd[1], 12)
        SL = 1 << 19
        for v in range(len(cur)):
            vy = d['verts'][v][1]
            if vy <= NT: continue
            w = 0 if vy >= ymax else rdiv((ymax - vy) * 65536, ymax - NT)
            bx = Cx + rdiv((key[v][0] - Kx) * sc, sk) + tx + F(key[v][0], 0)
            by = Cy + rdiv((key[v][1] - Ky) * sc, sk) + ty + F(key[v][0], 1)
            cur[v] = (clamp(bx + rsr((cur[v][0] - bx) * w, 16), -SL, SL),
                      clamp(by + rsr((cur[v][1] - by) * w, 16), -SL, SL), cur[v][2])
        ci, cf = rings(cur)
    else:
        ci, cf = rings(neck(cur))
    outer = [(kf[k][0] + rsr(cf[k][0] - kf[k][0], 1), kf[k][1] + rsr(cf[k][1] - kf[k][1], 1)) for k in range(nr)]
    wborder = border
    if body:
        for k in range(nr):
            vy = d['verts'][ring[k]][1]
            if vy <= NT: continue
            w = rdiv((ymax - vy) * 65536, ymax - NT)
            mx, my = M(kf[k][0], 0) + F(kf[k][0], 0), M(kf[k][1], 1) + F(kf[k][0], 1)
            outer[k] = (clamp(mx + rsr((outer[k][0] - mx) * w, 16), 0, WW), clamp(my + rsr((outer[k][1] - my) * w, 16), 0, HH))
        wborder = border[:]
        for i in range(nx + 2, 2 * nx + 1):   # the bottom edge's inner points slide along it
            wborder[i] = (clamp(M(border[i][0], 0) + F(border[i][0], 0), 16, WW - 16), HH)
    wcur = wborder + ci + outer
    if body:
        wcur = wcur + [(clamp(M(x, 0) + F(x, 0), -2**19, 2**19), clamp(M(y, 1) + F(x, 1), -2**19, 2**19))
                       for (x, y) in bodyk]
    wtri = delaunay(wkey)
    if wtri != [tuple(t) for t in d['wtri']]:
        print(f"{fn}: the warp triangulation differs from parke_delaunay's")
        return 1
    O = [K[p][:] for p in range(3)]
    b = 2; bc = (b + 1) // 2
    for t in wtri:
        x = [wcur[k][0] for k in t]; y = [wcur[k][1] for k in t]
        u = [wkey[k][0] for k in t]; v = [wkey[k][1] for k in t]
        if area2(x, y) <= 0: continue
        pu, pv = plane(x, y, 4, u, 12), plane(x, y, 4, v, 12)
        for px, py in pixels(x, y, 4, b, b, W - b, H - b):
            O[0][py * W + px] = sample(K[0], W, H, pu(px, py), pv(px, py))
        pu, pv = plane(x, y, 5, u, 11), plane(x, y, 5, v, 11)
        for px, py in pixels(x, y, 5, bc, bc, cw - bc, ch - bc):
            O[1][py * cw + px] = sample(K[1], cw, ch, pu(px, py), pv(px, py))
            O[2][py * cw + px] = sample(K[2], cw, ch, pu(px, py), pv(px, py))
    # texture patch (§13)
    P = d.get('patch')
    use_patch, ptri = False, [False] * len(tris)
    if P:
        ppos = [(X - 16 * P['px'], Y - 16 * P['py']) for (X, Y, _) in project(deform(d, P['pau']), P['pp'], focal)]
        pdims = [(P['pw'], P['ph']), ((P['pw'] + 1) // 2, (P['ph'] + 1) // 2)]
        mouthm = lambda t: t[3] in (1, 3, 4)
        for ti, t in enumerate(tris):
            U = [ppos[t[k]][0] for k in range(3)]; V = [ppos[t[k]][1] for k in range(3)]
            ptri[ti] = mouthm(t) and area2(U, V) > 0 and all(0 <= U[k] <= 16 * P['pw'] and 0 <= V[k] <= 16 * P['ph'] for k in range(3))
        corners = set(v for t in tris if mouthm(t) for v in t[:3])
        mouth_unit = any(vi in corners for (vi, _, _, _) in d['disp'] if vi < nv)
        c_, k_, p_ = (clamp(a, d['umin'], d['umax']) for a in (d['au'], d['kau'], P['pau']))
        use_patch = mouth_unit and abs(c_ - p_) < abs(c_ - k_)
    # head
    Z = [2**31 - 1] * (W * H); Zc = [2**31 - 1] * (cw * ch)
    for ti, t in enumerate(tris):
        x = [cur[t[k]][0] for k in range(3)]; y = [cur[t[k]][1] for k in range(3)]
        if area2(x, y) <= 0: continue
        z = [cur[t[k]][2] for k in range(3)]
        if use_patch and ptri[ti]:
            U = [ppos[t[k]][0] for k in range(3)]; V = [ppos[t[k]][1] for k in range(3)]
            for ps in range(2):
                sub = 4 + ps; tw, th = (W, H) if ps == 0 else (cw, ch); ZB = Z if ps == 0 else Zc
                Pz, Pu, Pv = plane(x, y, sub, z, 1 - ps), plane(x, y, sub, U, 12 - ps), plane(x, y, sub, V, 12 - ps)
                for px, py in pixels(x, y, sub, 0, 0, tw, th):
                    zz = clamp(Pz(px, py), -2**30, 2**30)
                    if zz >= ZB[py * tw + px]: continue
                    ZB[py * tw + px] = zz
                    for c in ([0] if ps == 0 else [1, 2]):
                        O[c][py * tw + px] = sample(P[['pY', 'pU', 'pV'][c]], *pdims[ps], Pu(px, py), Pv(px, py))
            continue
        u = [key[t[k]][0] for k in range(3)]; v = [key[t[k]][1] for k in range(3)]; zk = [key[t[k]][2] for k in range(3)]
        sk, sc = d['kp'][5], d['p'][5]
        front = kfront[ti] and not area2(u, v) * 3 * sc * sc < area2(x, y) * sk * sk
        cc = [corner(t, k) for k in range(3)]
        for ps in range(2):
            sub = 4 + ps
            tw, th = (W, H) if ps == 0 else (cw, ch)
            Pz, Pu, Pv, Pk = plane(x, y, sub, z, 1 - ps), plane(x, y, sub, u, 12 - ps), plane(x, y, sub, v, 12 - ps), plane(x, y, sub, zk, 1 - ps)
            comps = [0] if ps == 0 else [1, 2]
            Pf = {c: plane(x, y, sub, [cc[k][c] for k in range(3)], 16) for c in comps}
            ZB = Z if ps == 0 else Zc
            for px, py in pixels(x, y, sub, 0, 0, tw, th):
                zz = clamp(Pz(px, py), -2**30, 2**30)
                if zz >= ZB[py * tw + px]: continue
                ZB[py * tw + px] = zz
                A_u, A_v = Pu(px, py), Pv(px, py)
                if ps == 0: tx, ty, KK = A_u >> 16, A_v >> 16, Pk(px, py)
                else: tx, ty, KK = A_u >> 15, A_v >> 15, 2 * Pk(px, py)
                tx = clamp(tx, -1, W); ty = clamp(ty, -1, H)
                seen = front and KK - 2 * tol <= Dmax(tx, ty)
                for c in comps:
                    O[c][py * tw + px] = sample(K[c], tw, th, A_u, A_v) if seen else clip8(rsr(Pf[c](px, py), 16))
    # the head's shading (§8.6): a planar gain about the pose's translation and the offset,
    # faded in by the city-block distance to the nearest pixel the head did not draw (at most
    # 9; two chamfer passes here, doubling steps in the C code)
    sh = d.get('shade')
    if sh:
        cx, cy = d['p'][3] >> 16, d['p'][4] >> 16
        dist = [9 if z != 2**31 - 1 else 0 for z in Z]
        for py in range(H):
            for px in range(W):
                i = py * W + px
                if px > 0: dist[i] = min(dist[i], dist[i - 1] + 1)
                if py > 0: dist[i] = min(dist[i], dist[i - W] + 1)
        for py in range(H - 1, -1, -1):
            for px in range(W - 1, -1, -1):
                i = py * W + px
                if px < W - 1: dist[i] = min(dist[i], dist[i + 1] + 1)
                if py < H - 1: dist[i] = min(dist[i], dist[i + W] + 1)
        for py in range(H):
            for px in range(W):
                i = py * W + px
                if dist[i] < 2: continue
                G = clamp((sh[0] + sh[1] * (px - cx) + sh[2] * (py - cy)) >> 4, -4096, 4096)
                e = ((O[0][i] * G + 2048) >> 12) + ((sh[3] + 8) >> 4)
                O[0][i] = clip8(O[0][i] + ((e * (dist[i] - 1) + 4) >> 3))
    names = ['oY', 'oU', 'oV']
    bad = 0
    for p in range(3):
        diff = sum(1 for a, bb in zip(O[p], d[names[p]]) if a != bb)
        print(f"{fn}: plane {p}: {diff} of {len(O[p])} samples differ")
        bad += diff
    return bad

if __name__ == '__main__':
    sys.exit(1 if sum(main(f) for f in sys.argv[1:]) else 0)
