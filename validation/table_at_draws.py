"""A response table read at the direct estimate's own encounters (`direct_draws.rs` writes them):
the encounters' sum of squared kicks (each divided by its nearest cell's read-out bias, as the
direct estimate does) against the table's R at each draw, with the interpolation the program uses
(linear in R over ln M, ln b and u), with ln R cubic in ln b, on every other b or M node, and with
the nearest node; then how heavy the Galactic-centre tail is and where its largest terms come from.

    cargo run --release --locked --example direct_draws -- 200000 draws.csv
    python3 validation/table_at_draws.py draws.csv data/kick_response_analytic.json
"""
import json
import sys

import numpy as np

d = np.genfromtxt(sys.argv[1], delimiter=",", names=True)
N = len(d)
t = json.load(open(sys.argv[2]))["table"]
M0=np.array(t['masses_msun']);B0=np.array(t['impact_parameters_kpc']);U=np.array(t['speeds_km_s'])
p=t['low_speed_exponent']
def tab(name): return np.array(t[name]).reshape(len(M0),len(B0),len(U))
near=lambda nodes,x: np.abs(np.log(nodes)[None,:]-np.log(x)[:,None]).argmin(1)
cell=(near(M0,d['m'])*len(B0)+near(B0,d['b']))*len(U)+near(U,d['u'])
n=len(M0)*len(B0)*len(U)
i2=d['i_fc']**2/d['msq']; e2=d['e_fc']**2/d['msq']
with np.errstate(all='ignore'):
    corr=(np.bincount(cell,e2,n)/np.bincount(cell,i2,n))[cell]
sfc=d['s_fc']**2/d['msq']*corr; sgc=d['s_gc']**2/d['msq']*corr
def brk(nodes,x):
    xs=np.log(nodes); xx=np.log(x)
    j=np.clip(np.searchsorted(xs,xx)-1,0,len(xs)-2)
    w=np.clip((xx-xs[j])/(xs[j+1]-xs[j]),0,1); return j,w
def uw():
    uu=np.maximum(d['u'],U[0]); ju=np.clip(np.searchsorted(U,uu)-1,0,len(U)-2)
    return ju,np.clip((uu-U[ju])/(U[ju+1]-U[ju]),0,1)
def low(out):
    l=d['u']<U[0]; out[l]*=(d['u'][l]/U[0])**p; return out
def lin(T,M,B):
    jm,wm=brk(M,d['m']); jb,wb=brk(B,d['b']); ju,wu=uw()
    out=np.zeros(N)
    for c,wc in [(0,1-wu),(1,wu)]:
        for a,wa in [(0,1-wm),(1,wm)]:
            for b_,wbb in [(0,1-wb),(1,wb)]:
                out+=wc*wa*wbb*T[jm+a,jb+b_,ju+c]
    return low(out)
def cr1(vals, xs, j, tt):
    n=vals.shape[1]; ar=np.arange(len(j))
    pa=vals[ar,j]; pb=vals[ar,j+1]; h=xs[j+1]-xs[j]; chord=pb-pa
    jm=np.maximum(j-1,0); jp=np.minimum(j+2,n-1)
    ma=np.where(j>0,(pb-vals[ar,jm])/(xs[j+1]-xs[jm])*h,chord)
    mb=np.where(j+2<n,(vals[ar,jp]-pa)/(xs[jp]-xs[j])*h,chord)
    t2=tt*tt;t3=t2*tt
    q=(2*t3-3*t2+1)*pa+(t3-2*t2+tt)*ma+(-2*t3+3*t2)*pb+(t3-t2)*mb
    return np.clip(q,np.minimum(pa,pb),np.maximum(pa,pb))
def logcubic(T,M,B):
    L=np.log(np.maximum(T,1e-300)); jm,wm=brk(M,d['m']); jb,wb=brk(B,d['b']); ju,wu=uw()
    out=np.zeros(N); ar=np.arange(N)
    for c,wc in [(0,1-wu),(1,wu)]:
        al=np.zeros((N,len(M)))
        for i in range(len(M)):
            al[:,i]=cr1(L[i].T[ju+c],np.log(B),jb,wb)
        out+=wc*np.exp((1-wm)*al[ar,jm]+wm*al[ar,jm+1])
    return low(out)
for col,dv,fr in [('response_inertial',sfc,'FC'),('response_galactic_centre_per_fixed_impulse',sgc,'GC')]:
    T=tab(col); allm=list(range(len(M0))); allb=list(range(len(B0)))
    oddb=list(range(0,len(B0),2)); oddb=oddb+([len(B0)-1] if oddb[-1]!=len(B0)-1 else [])
    oddm=list(range(0,len(M0),2)); oddm=oddm+([len(M0)-1] if oddm[-1]!=len(M0)-1 else [])
    sub=lambda mi,bi: (T[np.ix_(mi,bi,range(len(U)))],M0[mi],B0[bi])
    r=lambda x: "%+.1f%%"%(100*(x.mean()/dv.mean()-1))
    print(fr,"direct terms mean %.5f +- %.5f | linear %s | ln R cubic-b %s | linear, every other b %s | every other M %s | nearest %s"%(dv.mean(),dv.std()/N**.5,r(lin(T,M0,B0)),r(logcubic(T,M0,B0)),r(lin(*sub(allm,oddb))),r(lin(*sub(oddm,allb))),r(np.array(t[col])[cell])))
x = np.sort(sgc[sgc > 0])[::-1]
k = max(len(x) // 1000, 10)
alpha = 1 / np.mean(np.log(x[:k] / x[k]))
print("GC tail: Hill index %.2f +- %.2f over the largest %d; the largest 0.1%% carry %.3f" % (alpha, alpha / np.sqrt(k), k, x[:k].sum() / x.sum()))
print("the 20 largest GC terms: M [M_sun], b [kpc], u [km/s], line's distance from the centre [kpc], term")
for j in np.argsort(-sgc)[:20]:
    print("  %.2e %7.2f %6.1f %7.2f %7.1f" % (d["m"][j], d["b"][j], d["u"][j], d["d_c"][j], sgc[j]))
