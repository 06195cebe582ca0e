/* The C yardstick of the Rust Biot-Savart kernel (benchmarks/run.py compiles and runs it beside the Rust kernel).
   Source: the reference kernel supplied with the fwmav project brief, kept here unchanged below this note. */
/* Reference throughput of a plain, compiler-vectorised regularised Biot-Savart kernel (straight vortex
   segments -> points, f64, structure of arrays, OpenMP over target points). Build and run:
     gcc -O3 -march=native -ffast-math -fopenmp biot_savart_limit.c -o bsl -lm && OMP_NUM_THREADS=2 ./bsl 4000 8000 8
   It prints segment-point interactions per second: the yardstick for the Rust kernel on the same machine. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <omp.h>
static double now(void){ return omp_get_wtime(); }
int main(int argc, char **argv){
  int np = argc > 1 ? atoi(argv[1]) : 4000;   /* target points */
  int ns = argc > 2 ? atoi(argv[2]) : 8000;   /* segments */
  int reps = argc > 3 ? atoi(argv[3]) : 10;
  double *px=malloc(8*np),*py=malloc(8*np),*pz=malloc(8*np);
  double *ux=calloc(np,8),*uy=calloc(np,8),*uz=calloc(np,8);
  double *ax=malloc(8*ns),*ay=malloc(8*ns),*az=malloc(8*ns);
  double *bx=malloc(8*ns),*by=malloc(8*ns),*bz=malloc(8*ns),*g=malloc(8*ns);
  srand(1);
  for(int i=0;i<np;i++){px[i]=rand()/(double)RAND_MAX;py[i]=rand()/(double)RAND_MAX;pz[i]=rand()/(double)RAND_MAX;}
  for(int j=0;j<ns;j++){ax[j]=rand()/(double)RAND_MAX;ay[j]=rand()/(double)RAND_MAX;az[j]=rand()/(double)RAND_MAX;
    bx[j]=ax[j]+0.01;by[j]=ay[j]+0.02;bz[j]=az[j]-0.01;g[j]=1.0;}
  const double eps2 = 1e-10, inv4pi = 0.25/M_PI;
  double best=1e30;
  for(int r=0;r<reps;r++){
    double t0=now();
    #pragma omp parallel for schedule(static)
    for(int i=0;i<np;i++){
      double sx=0,sy=0,sz=0, x=px[i],y=py[i],z=pz[i];
      #pragma omp simd reduction(+:sx,sy,sz)
      for(int j=0;j<ns;j++){
        double r1x=x-ax[j],r1y=y-ay[j],r1z=z-az[j];
        double r2x=x-bx[j],r2y=y-by[j],r2z=z-bz[j];
        double cx=r1y*r2z-r1z*r2y, cy=r1z*r2x-r1x*r2z, cz=r1x*r2y-r1y*r2x;
        double c2=cx*cx+cy*cy+cz*cz;
        double r0x=bx[j]-ax[j],r0y=by[j]-ay[j],r0z=bz[j]-az[j];
        double l2=r0x*r0x+r0y*r0y+r0z*r0z;
        double n1=sqrt(r1x*r1x+r1y*r1y+r1z*r1z), n2=sqrt(r2x*r2x+r2y*r2y+r2z*r2z);
        double d=r0x*(r1x/n1-r2x/n2)+r0y*(r1y/n1-r2y/n2)+r0z*(r1z/n1-r2z/n2);
        double k=g[j]*inv4pi*d/(c2+eps2*l2);
        sx+=k*cx; sy+=k*cy; sz+=k*cz;
      }
      ux[i]=sx;uy[i]=sy;uz[i]=sz;
    }
    double t=now()-t0; if(t<best)best=t;
  }
  double chk=0; for(int i=0;i<np;i++) chk+=ux[i]+uy[i]+uz[i];
  printf("threads=%d points=%d segments=%d best=%.4fs interactions/s=%.3e checksum=%.6e\n",
         omp_get_max_threads(),np,ns,best,(double)np*ns/best,chk);
  return 0;
}
