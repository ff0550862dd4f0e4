# Figures of docs/model.md from the CSVs written by docs/figures/make_model_figures.
set datafile separator ","
set terminal pngcairo size 900,620 font "DejaVu Sans,10"
set grid
deg = 180.0 / pi

set output "docs/figures/large_deflection.png"
set multiplot layout 2,1 title "Large-deflection manoeuvre, paper gyroscope (hosmid simulate --excitation large-deflection)"
set ylabel "angle (deg)"
plot "results/figures/large_deflection.csv" using 1:($2*deg) skip 1 with lines lw 2 title "pitch θ", \
     "" using 1:($3*deg) skip 1 with lines lw 2 title "yaw ψ"
set xlabel "t (s)"
set ylabel "torque (N·m)"
plot "results/figures/large_deflection.csv" using 1:4 skip 1 with steps title "τ1", \
     "" using 1:5 skip 1 with steps title "τ2"
unset multiplot

set output "docs/figures/multisine.png"
unset xlabel
set multiplot layout 2,1 title "Default multisine excitation (docs/conventions.md §4), paper gyroscope"
set ylabel "angle (deg)"
plot "results/figures/multisine.csv" using 1:($2*deg) skip 1 with lines lw 2 title "pitch θ", \
     "" using 1:($3*deg) skip 1 with lines lw 2 title "yaw ψ"
set xlabel "t (s)"
set ylabel "torque (N·m)"
plot "results/figures/multisine.csv" using 1:4 skip 1 with lines title "τ1", \
     "" using 1:5 skip 1 with lines title "τ2"
unset multiplot
