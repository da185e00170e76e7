# Short runs of the programs as tests (included by examples/CMakeLists.txt when tests are on):
# water_bed and air_bed for a few milliseconds of simulated time with every analyser on, a sweep
# of two tiny runs, and plot.py on the sweep (when Python 3 with numpy and matplotlib is found).
# All of it takes well under two minutes on one core.

set(_ex_work ${CMAKE_CURRENT_BINARY_DIR}/program_tests)
file(MAKE_DIRECTORY ${_ex_work})

# A small packing made here, so no test waits for a bed to settle: a lattice of 3 mm spheres over
# 4 mm spheres (spacing 4.2 mm, no contacts) in the default 0.05 m column; lengths in micrometres.
set(_packing ${_ex_work}/lattice_packing.csv)
set(_csv "x,y,z,radius,species\n")
foreach(layer RANGE 0 3)
  if(layer LESS 2)
    set(_r 2000)
    set(_species 1)
  else()
    set(_r 1500)
    set(_species 0)
  endif()
  math(EXPR _z "2100 + ${layer} * 4200")
  math(EXPR _rmax2 "(25000 - 2100) * (25000 - 2100)")
  foreach(ix RANGE -5 5)
    foreach(iy RANGE -5 5)
      math(EXPR _x "${ix} * 4200")
      math(EXPR _y "${iy} * 4200")
      math(EXPR _d2 "${_x} * ${_x} + ${_y} * ${_y}")
      if(_d2 LESS _rmax2)
        set(_csv "${_csv}${_x}e-6,${_y}e-6,${_z}e-6,${_r}e-6,${_species}\n")
      endif()
    endforeach()
  endforeach()
endforeach()
file(WRITE ${_packing} "${_csv}")

# A checker: every file of FILES (separated by '|') exists and is not empty.
set(_check ${_ex_work}/check_files.cmake)
file(WRITE ${_check} [=[
string(REPLACE "|" ";" _files "${FILES}")
foreach(f IN LISTS _files)
  if(NOT EXISTS "${f}")
    message(FATAL_ERROR "missing output: ${f}")
  endif()
  file(SIZE "${f}" _size)
  if(_size EQUAL 0)
    message(FATAL_ERROR "empty output: ${f}")
  endif()
endforeach()
message(STATUS "all outputs present")
]=])

set(_run_opts --packing ${_packing} --end-time 0.01 --analyse-every 0.005 --write-every 0.005 --threads 1)

# water_bed: a short run with every analyser, then its files.
add_test(NAME "programs: water_bed short run" COMMAND water_bed ${_run_opts} --out ${_ex_work}/water_bed)
set_tests_properties("programs: water_bed short run" PROPERTIES FIXTURES_SETUP water_bed_run TIMEOUT 60)
set(_wb ${_ex_work}/water_bed)
set(_wb_files ${_wb}/summary.json ${_wb}/timeseries.csv ${_wb}/pressure_drop.csv ${_wb}/bed_height.csv
    ${_wb}/lacey_5mm.csv ${_wb}/lacey_7p5mm.csv ${_wb}/lacey_10mm.csv ${_wb}/msd.csv ${_wb}/trajectories.csv
    ${_wb}/coordination_number.csv ${_wb}/contact_force_pdf.csv ${_wb}/drag_force_pdf.csv ${_wb}/radial_profile.csv
    ${_wb}/axial_profile.csv ${_wb}/fluid_velocity_fluctuation.csv ${_wb}/mid_plane.csv ${_wb}/species_layers.csv
    ${_wb}/time_average.csv ${_wb}/time_average.h5 ${_wb}/time_average.xdmf
    ${_wb}/particles.h5
    ${_wb}/fluid.h5)
string(REPLACE ";" "|" _wb_files "${_wb_files}")
add_test(NAME "programs: water_bed writes every analyser's file"
         COMMAND ${CMAKE_COMMAND} "-DFILES=${_wb_files}" -P ${_check})
set_tests_properties("programs: water_bed writes every analyser's file" PROPERTIES FIXTURES_REQUIRED water_bed_run)
add_test(NAME "programs: water_bed summary holds the analysers' means"
         COMMAND ${CMAKE_COMMAND} -E cat ${_wb}/summary.json)
set_tests_properties("programs: water_bed summary holds the analysers' means" PROPERTIES
  FIXTURES_REQUIRED water_bed_run
  PASS_REGULAR_EXPRESSION "\"lacey_mean\".*\"msd_small_final\".*\"msd_large_final\".*\"coordination_mean_all\".*\"fluid_velocity_fluctuation\".*\"large_layer_height_m\".*\"analysis_overhead_fraction\"")

# air_bed: the same program with the other medium, without the analysers.
add_test(NAME "programs: air_bed short run without analysers"
         COMMAND air_bed ${_run_opts} --no-analyse --out ${_ex_work}/air_bed)
set_tests_properties("programs: air_bed short run without analysers" PROPERTIES TIMEOUT 60)

# water_bed with the large-particle void fraction, every particle spread: runs and says so.
add_test(NAME "programs: water_bed with --void-fraction spread"
         COMMAND water_bed ${_run_opts} --no-analyse --void-fraction spread --spread-above 0 --out ${_ex_work}/water_bed_spread)
set_tests_properties("programs: water_bed with --void-fraction spread" PROPERTIES FIXTURES_SETUP water_bed_spread TIMEOUT 60)
add_test(NAME "programs: water_bed spread summary names the scheme and the clamp"
         COMMAND ${CMAKE_COMMAND} -E cat ${_ex_work}/water_bed_spread/summary.json)
set_tests_properties("programs: water_bed spread summary names the scheme and the clamp" PROPERTIES
  FIXTURES_REQUIRED water_bed_spread
  PASS_REGULAR_EXPRESSION "\"void_fraction_scheme\": \"spread\".*\"spread_factor\": 1.8.*\"spread_above_diameter_over_cell\": 0.*\"void_fraction_clipped_volume_share\"")
add_test(NAME "programs: water_bed refuses --spread-factor without the spread scheme"
         COMMAND water_bed --packing ${_packing} --spread-factor 2 --dry-run)
set_tests_properties("programs: water_bed refuses --spread-factor without the spread scheme" PROPERTIES
  PASS_REGULAR_EXPRESSION "error: --spread-factor 2 applies to --void-fraction spread only")

# void_fraction_report on the small packing: the four schemes' clamp, and its CSV.
add_test(NAME "programs: void_fraction_report"
         COMMAND void_fraction_report --packing ${_packing} --cells 12,12,40 --out ${_ex_work}/void_fraction_report)
set_tests_properties("programs: void_fraction_report" PROPERTIES
  PASS_REGULAR_EXPRESSION "divided .*centre .*spread \\(d > 1.5 cells, 1.8\\) .*spread \\(every particle, 1.8\\) .*written .*void_fraction_report.csv")
add_test(NAME "programs: void_fraction_report needs a packing" COMMAND void_fraction_report)
set_tests_properties("programs: void_fraction_report needs a packing" PROPERTIES
  PASS_REGULAR_EXPRESSION "error: --packing is required")

# bed_expansion for the 3 + 8 mm validation bed: the references its runs are compared with.
add_test(NAME "programs: bed_expansion of the validation bed"
         COMMAND bed_expansion --out ${_ex_work}/bed_expansion)
set_tests_properties("programs: bed_expansion of the validation bed" PROPERTIES
  PASS_REGULAR_EXPRESSION "3 mm beads: u_t 0.332[0-9] m/s \\(standard drag curve; Di Felice's 0.275[0-9]\\).*0.170 \\|.*written .*expansion.csv")

add_test(NAME "programs: bed_expansion refuses a velocity that carries a layer out"
         COMMAND bed_expansion --us 0.141,0.3 --out ${_ex_work}/bed_expansion_bad)
set_tests_properties("programs: bed_expansion refuses a velocity that carries a layer out" PROPERTIES
  PASS_REGULAR_EXPRESSION "error: --us 0.3 m/s is at or above 0.275[0-9] m/s")

# The study's grids (its mesh study) by name, and a --cells that disagrees.
add_test(NAME "programs: water_bed --grid coarse is the study's coarse grid"
         COMMAND water_bed --column-diameter 0.14 --column-height 0.45 --grid coarse --dry-run)
set_tests_properties("programs: water_bed --grid coarse is the study's coarse grid" PROPERTIES
  PASS_REGULAR_EXPRESSION "grid 31x31x84")
add_test(NAME "programs: water_bed --grid fine is the study's fine grid"
         COMMAND water_bed --column-diameter 0.14 --column-height 0.45 --grid fine --dry-run)
set_tests_properties("programs: water_bed --grid fine is the study's fine grid" PROPERTIES
  PASS_REGULAR_EXPRESSION "grid 45x47x126")
add_test(NAME "programs: water_bed refuses --cells that disagree with --grid"
         COMMAND water_bed --column-diameter 0.14 --column-height 0.45 --grid fine --cells 37,39,105 --dry-run)
set_tests_properties("programs: water_bed refuses --cells that disagree with --grid" PROPERTIES
  PASS_REGULAR_EXPRESSION "error: --cells 37,39,105 disagrees with --grid fine \\(45,47,126 cells")

# Bad analyser options: a clear error, exit code 2.
add_test(NAME "programs: water_bed refuses a Lacey cell of 0"
         COMMAND water_bed --packing ${_packing} --lacey-cells 0.005,0 --dry-run)
set_tests_properties("programs: water_bed refuses a Lacey cell of 0" PROPERTIES
  PASS_REGULAR_EXPRESSION "error: .*lacey-cells")
add_test(NAME "programs: water_bed refuses --analyse-every beyond --end-time"
         COMMAND water_bed --packing ${_packing} --end-time 0.01 --analyse-every 0.1 --dry-run)
set_tests_properties("programs: water_bed refuses --analyse-every beyond --end-time" PROPERTIES
  PASS_REGULAR_EXPRESSION "error: --analyse-every 0.1 s is longer than --end-time 0.01 s")

# sweep: two tiny runs in parallel, then its tables.
add_test(NAME "programs: sweep of two runs"
         COMMAND sweep --medium water --us-over-umf-list 1,3 --jobs 2 ${_run_opts} --out ${_ex_work}/sweep)
set_tests_properties("programs: sweep of two runs" PROPERTIES FIXTURES_SETUP sweep_run TIMEOUT 90)
set(_sw ${_ex_work}/sweep)
add_test(NAME "programs: sweep writes sweep.csv and sweep_summary.json"
         COMMAND ${CMAKE_COMMAND} "-DFILES=${_sw}/sweep.csv|${_sw}/sweep_summary.json|${_sw}/water_1/summary.json|${_sw}/water_3/summary.json"
                 -P ${_check})
set_tests_properties("programs: sweep writes sweep.csv and sweep_summary.json" PROPERTIES FIXTURES_REQUIRED sweep_run)
add_test(NAME "programs: sweep.csv columns" COMMAND ${CMAKE_COMMAND} -E cat ${_sw}/sweep.csv)
set_tests_properties("programs: sweep.csv columns" PROPERTIES FIXTURES_REQUIRED sweep_run
  PASS_REGULAR_EXPRESSION "^medium,us_over_umf,us,.*pressure_drop_mean_pa.*lacey_mean.*\nwater,1,.*\nwater,3,")
# --collect gathers the runs already made (here the fixture's) without running them again.
add_test(NAME "programs: sweep --collect gathers existing runs"
         COMMAND sweep --medium water --us-over-umf-list 1,3 --collect --out ${_sw})
set_tests_properties("programs: sweep --collect gathers existing runs" PROPERTIES FIXTURES_REQUIRED sweep_run
  PASS_REGULAR_EXPRESSION "collecting 2 runs.*sweep: 2 runs -> ")
add_test(NAME "programs: sweep --collect refuses a run that is not there"
         COMMAND sweep --medium water --us-over-umf-list 1,2 --collect --out ${_sw})
set_tests_properties("programs: sweep --collect refuses a run that is not there" PROPERTIES FIXTURES_REQUIRED sweep_run
  PASS_REGULAR_EXPRESSION "error: --collect: .*water_2/summary.json does not exist")
add_test(NAME "programs: sweep --collect refuses bed options" COMMAND sweep --collect --end-time 1)
set_tests_properties("programs: sweep --collect refuses bed options" PROPERTIES
  PASS_REGULAR_EXPRESSION "error: --collect runs nothing, so --end-time has no effect")
add_test(NAME "programs: sweep refuses --us" COMMAND sweep --us 0.1)
set_tests_properties("programs: sweep refuses --us" PROPERTIES PASS_REGULAR_EXPRESSION "error: --us cannot be given to sweep")

add_test(NAME "programs: sweep refuses an unsorted Us/Umf list" COMMAND sweep --us-over-umf-list 1,3,2 --out ${_ex_work}/sweep_unsorted)
set_tests_properties("programs: sweep refuses an unsorted Us/Umf list" PROPERTIES
  PASS_REGULAR_EXPRESSION "error: --us-over-umf-list 2 follows 3")
add_test(NAME "programs: water_bed refuses a PDF time beyond --end-time"
         COMMAND water_bed --packing ${_packing} --end-time 0.01 --pdf-times 0,0.02 --dry-run)
set_tests_properties("programs: water_bed refuses a PDF time beyond --end-time" PROPERTIES
  PASS_REGULAR_EXPRESSION "error: --pdf-times 0.02 s is after --end-time 0.01 s")
add_test(NAME "programs: water_bed refuses a Lacey window that ends before it starts"
         COMMAND water_bed --packing ${_packing} --end-time 0.01 --lacey-from 0.5 --dry-run)
set_tests_properties("programs: water_bed refuses a Lacey window that ends before it starts" PROPERTIES
  PASS_REGULAR_EXPRESSION "error: --lacey-from 0.5 s is after --end-time 0.01 s")

# plot.py on the sweep (and its runs), when Python 3 with numpy and matplotlib is there.
set(_plot_python "")
foreach(_py /usr/bin/python3 python3)
  find_program(_py_path NAMES ${_py} NO_CACHE)
  if(_py_path)
    execute_process(COMMAND ${_py_path} -c "import numpy, matplotlib" RESULT_VARIABLE _py_rc OUTPUT_QUIET ERROR_QUIET)
    if(_py_rc EQUAL 0)
      set(_plot_python ${_py_path})
      break()
    endif()
  endif()
  unset(_py_path)
endforeach()
if(_plot_python)
  add_test(NAME "programs: plot.py on the sweep"
           COMMAND ${_plot_python} ${CMAKE_CURRENT_SOURCE_DIR}/plot.py ${_sw})
  set_tests_properties("programs: plot.py on the sweep" PROPERTIES FIXTURES_REQUIRED sweep_run TIMEOUT 90
    PASS_REGULAR_EXPRESSION "sweep_pressure_drop.png.*water_3/trajectories.png")
else()
  message(STATUS "examples: no Python 3 with numpy and matplotlib (Debian: python3-numpy python3-matplotlib); the plot.py test is skipped")
endif()

# Case files: the short run's resolved case.toml repeats it (the same time series, row for row),
# flags given beside --case override its keys, and a bad case file is refused before anything is
# written (its output directory must not appear).
add_test(NAME "programs: water_bed --case DIR/case.toml repeats the run"
         COMMAND water_bed --case ${_wb}/case.toml --out ${_ex_work}/water_bed_case)
set_tests_properties("programs: water_bed --case DIR/case.toml repeats the run" PROPERTIES
  FIXTURES_REQUIRED water_bed_run FIXTURES_SETUP water_bed_case_run TIMEOUT 60)
add_test(NAME "programs: the repeated case's time series equals the run's"
         COMMAND ${CMAKE_COMMAND} -E compare_files ${_wb}/timeseries.csv ${_ex_work}/water_bed_case/timeseries.csv)
set_tests_properties("programs: the repeated case's time series equals the run's" PROPERTIES
  FIXTURES_REQUIRED water_bed_case_run)
add_test(NAME "programs: a flag beside --case overrides the file's key"
         COMMAND water_bed --case ${_wb}/case.toml --us-over-umf 2 --void-fraction centre --dry-run)
set_tests_properties("programs: a flag beside --case overrides the file's key" PROPERTIES
  FIXTURES_REQUIRED water_bed_run PASS_REGULAR_EXPRESSION "= 2 Umf, end time 0.01 s")
set(_refused ${_ex_work}/check_refused.cmake)
file(WRITE ${_refused} [=[
# Runs PROGRAM with --case CASE --out OUT: it must fail with MESSAGE on stderr and leave no OUT.
file(REMOVE_RECURSE "${OUT}")
execute_process(COMMAND "${PROGRAM}" --case "${CASE}" --out "${OUT}" RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(rc EQUAL 0)
  message(FATAL_ERROR "${CASE} was accepted")
endif()
string(FIND "${err}" "${MESSAGE}" at)
if(at EQUAL -1)
  message(FATAL_ERROR "expected '${MESSAGE}' in: ${err}")
endif()
if(EXISTS "${OUT}")
  message(FATAL_ERROR "a refused case wrote its output directory ${OUT}")
endif()
message(STATUS "refused (exit ${rc}): ${err}")
]=])
function(_bad_case name text message)
  file(WRITE ${_ex_work}/bad_case_${name}.toml "${text}\n")
  add_test(NAME "programs: water_bed refuses a case file with a bad ${name}, writing nothing"
           COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:water_bed> -DCASE=${_ex_work}/bad_case_${name}.toml
                   -DOUT=${_ex_work}/bad_case_${name} "-DMESSAGE=${message}" -P ${_refused})
endfunction()
_bad_case(key "us-over-unf = 2.0" "unknown key 'us-over-unf'; did you mean 'us-over-umf'?")
_bad_case(type "end-time = \"0.01\"" "key 'end-time' is a string, but --end-time takes a number")
_bad_case(value "restitution = 1.5" "option --restitution = 1.5 is out of range: it must lie in (0, 1]")
_bad_case(syntax "end-time = 0.01\ncells = [10, 10" "line 2, column 17: not valid TOML")

# A bed of fine beads (150 um glass) with the settle threshold of mm beads (1e-10 J, the kinetic
# energy of such a bead at 0.2 m/s) would count as settled while it falls: refused, naming the bound.
file(WRITE ${_ex_work}/fine_beads_default_threshold.toml
     "d-small = 0.00015\nd-large = 0.00015\nmass-small = 1e-5\nmass-large = 0.0\ndensity = 2500.0\n")
add_test(NAME "programs: settle_bed refuses fine beads with a settle threshold for mm beads, writing nothing"
         COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:settle_bed> -DCASE=${_ex_work}/fine_beads_default_threshold.toml
                 -DOUT=${_ex_work}/fine_beads_default_threshold
                 "-DMESSAGE=--kinetic-energy-threshold 1e-10 J is above 1e-2 of the small bead's m g d (6.5e-12 J"
                 -P ${_refused})

# settle_bed: a small poured bed (about 90 beads), and its case.toml repeats it bead for bead.
add_test(NAME "programs: settle_bed settles a small poured bed"
         COMMAND settle_bed --column-diameter 0.02 --column-height 0.06 --mass-small 0.002 --mass-large 0.002
                 --threads 1 --out ${_ex_work}/settle_bed)
set_tests_properties("programs: settle_bed settles a small poured bed" PROPERTIES FIXTURES_SETUP settle_bed_run
  TIMEOUT 60 PASS_REGULAR_EXPRESSION "settled 90 particles in .*holdup 0\\.[0-9]+.*case.toml, packing.csv")
add_test(NAME "programs: settle_bed --case DIR/case.toml repeats it"
         COMMAND settle_bed --case ${_ex_work}/settle_bed/case.toml --out ${_ex_work}/settle_bed_case)
set_tests_properties("programs: settle_bed --case DIR/case.toml repeats it" PROPERTIES
  FIXTURES_REQUIRED settle_bed_run FIXTURES_SETUP settle_bed_case_run TIMEOUT 60)
add_test(NAME "programs: the repeated settle_bed's packing equals the first's"
         COMMAND ${CMAKE_COMMAND} -E compare_files ${_ex_work}/settle_bed/packing.csv ${_ex_work}/settle_bed_case/packing.csv)
set_tests_properties("programs: the repeated settle_bed's packing equals the first's" PROPERTIES
  FIXTURES_REQUIRED settle_bed_case_run)

# A test that runs the CMake script SCRIPT on the outputs A and B of the tests FIXTURES.
function(add_comparison_test name script a b fixtures)
  add_test(NAME "${name}" COMMAND ${CMAKE_COMMAND} -DA=${a} -DB=${b} -P ${script})
  set_tests_properties("${name}" PROPERTIES FIXTURES_REQUIRED "${fixtures}")
endfunction()

# settle_bed_mpi (-DGRAINFLOW_MPI=ON): the same small poured bed on 2 ranks, whose progress line
# names each rank's particles; its settled bed holds the same 90 beads as settle_bed's at the same
# holdup within 9 %: the ranks sum the contact forces in another order, so the pour is another
# realization of the same random packing, not the one-process pour bead for bead, and over 8
# insertion seeds settle_bed's holdup is 0.483 +- 0.011 (0.469-0.498): 9 % is three standard
# deviations of the difference of two realizations (at 2 % the sanitizer build's pair failed: 0.4733 against 0.4612).
# The MPI DEM's tests (tests/mpi) compare the physics to rounding.
if(TARGET settle_bed_mpi)
  add_test(NAME "programs: settle_bed_mpi settles the small poured bed on 2 ranks"
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 --oversubscribe $<TARGET_FILE:settle_bed_mpi>
                   --column-diameter 0.02 --column-height 0.06 --mass-small 0.002 --mass-large 0.002
                   --out ${_ex_work}/settle_bed_mpi)
  set_tests_properties("programs: settle_bed_mpi settles the small poured bed on 2 ranks" PROPERTIES
    FIXTURES_SETUP settle_bed_mpi_run PROCESSORS 2 TIMEOUT 120
    ENVIRONMENT "OMP_NUM_THREADS=1;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;ASAN_OPTIONS=detect_leaks=0"
    PASS_REGULAR_EXPRESSION "particles per rank [0-9]+ [0-9]+ \\(load imbalance [0-9.]+\\).*settled 90 particles on 2 ranks")
  set(_same_bed ${_ex_work}/check_same_bed.cmake)
  file(WRITE ${_same_bed} [=[
# A and B are summary.json files of settled beds: the same particle count, holdups within 9 %.
file(READ "${A}" a)
file(READ "${B}" b)
string(JSON na GET "${a}" particles)
string(JSON nb GET "${b}" particles)
string(JSON ha GET "${a}" holdup_threshold_rule)
string(JSON hb GET "${b}" holdup_threshold_rule)
if(NOT na EQUAL nb)
  message(FATAL_ERROR "${na} particles against ${nb}")
endif()
if(ha GREATER hb)
  set(hi ${ha})
  set(lo ${hb})
else()
  set(hi ${hb})
  set(lo ${ha})
endif()
# CMake has no floating-point arithmetic: compare hi <= 1.09 lo in parts per million.
string(REGEX REPLACE "^0\\.([0-9]*)$" "\\1" hi_digits "${hi}000000")
string(REGEX REPLACE "^0\\.([0-9]*)$" "\\1" lo_digits "${lo}000000")
string(SUBSTRING "${hi_digits}" 0 6 hi_ppm)
string(SUBSTRING "${lo_digits}" 0 6 lo_ppm)
math(EXPR bound "${lo_ppm} * 109 / 100")
if(hi_ppm GREATER bound)
  message(FATAL_ERROR "holdups ${ha} and ${hb} differ by more than 9 %")
endif()
message(STATUS "${na} particles; holdups ${ha} and ${hb}")
]=])
  add_comparison_test("programs: settle_bed_mpi's bed holds settle_bed's 90 beads at its holdup (9 %)" ${_same_bed}
                      ${_ex_work}/settle_bed/summary.json ${_ex_work}/settle_bed_mpi/summary.json
                      "settle_bed_run;settle_bed_mpi_run")
endif()

# water_bed_mpi (-DGRAINFLOW_MPI=ON): the short run of the lattice packing on 2 ranks, its progress
# line naming each rank's particles; its bed height and pressure drop are water_bed's (the same
# run, --no-analyse) to 7 significant digits (the ranks add the contact forces, the mapping's and
# the pressure solver's sums in another order: 1e-11 here); stopped at its checkpoint and
# continued, the series equals the straight run's byte for byte; a decomposition that is not the
# rank count is refused on rank 0, naming both.
if(TARGET water_bed_mpi)
  set(_mpi_env "OMP_NUM_THREADS=1;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;ASAN_OPTIONS=detect_leaks=0")
  set(_mpirun ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 --oversubscribe)
  set(_wbm_opts --packing ${_packing} --analyse-every 0.005 --threads 1 --checkpoint-every 0.005)
  add_test(NAME "programs: water_bed_mpi runs the short run on 2 ranks"
           COMMAND ${_mpirun} $<TARGET_FILE:water_bed_mpi> ${_wbm_opts} --end-time 0.01 --progress-every 1e-9
                   --out ${_ex_work}/water_bed_mpi)
  set_tests_properties("programs: water_bed_mpi runs the short run on 2 ranks" PROPERTIES
    FIXTURES_SETUP water_bed_mpi_run PROCESSORS 2 TIMEOUT 120 ENVIRONMENT "${_mpi_env}"
    PASS_REGULAR_EXPRESSION "particles per rank [0-9]+ [0-9]+ \\(load imbalance [0-9.]+, [0-9]+ rebalances\\).*t = 0.01 s on 2 ranks, 388 particles")
  add_test(NAME "programs: water_bed without analysers, for water_bed_mpi"
           COMMAND water_bed ${_wbm_opts} --end-time 0.01 --no-analyse --out ${_ex_work}/water_bed_plain)
  set_tests_properties("programs: water_bed without analysers, for water_bed_mpi" PROPERTIES
    FIXTURES_SETUP water_bed_plain_run TIMEOUT 60)
  set(_same_series ${_ex_work}/check_same_series.cmake)
  file(WRITE ${_same_series} [=[
# A and B are timeseries.csv files: the same times, and columns 2 and 3 (bed height, pressure
# drop) equal to 7 significant digits. CMake has no floating-point arithmetic: the digits are
# compared as text, after the leading zeros.
file(STRINGS "${A}" a)
file(STRINGS "${B}" b)
list(LENGTH a na)
list(LENGTH b nb)
if(NOT na EQUAL nb OR na LESS 2)
  message(FATAL_ERROR "${na} rows against ${nb}")
endif()
function(digits value out)
  string(REGEX REPLACE "[-.]" "" d "${value}")
  string(REGEX REPLACE "^0+" "" d "${d}")
  string(SUBSTRING "${d}0000000" 0 7 d)
  set(${out} ${d} PARENT_SCOPE)
endfunction()
math(EXPR last "${na} - 1")
foreach(i RANGE 1 ${last})
  list(GET a ${i} ra)
  list(GET b ${i} rb)
  string(REPLACE "," ";" ra "${ra}")
  string(REPLACE "," ";" rb "${rb}")
  foreach(c 1 2)
    list(GET ra ${c} va)
    list(GET rb ${c} vb)
    digits(${va} da)
    digits(${vb} db)
    if(NOT da STREQUAL db)
      message(FATAL_ERROR "row ${i}, column ${c}: ${va} against ${vb}")
    endif()
  endforeach()
endforeach()
message(STATUS "${last} rows agree")
]=])
  add_comparison_test("programs: water_bed_mpi's bed height and pressure drop are water_bed's" ${_same_series}
                      ${_ex_work}/water_bed_mpi/timeseries.csv ${_ex_work}/water_bed_plain/timeseries.csv
                      "water_bed_mpi_run;water_bed_plain_run")
  add_test(NAME "programs: water_bed_mpi stopped at its checkpoint"
           COMMAND ${_mpirun} $<TARGET_FILE:water_bed_mpi> ${_wbm_opts} --end-time 0.005 --out ${_ex_work}/water_bed_mpi_cont)
  set_tests_properties("programs: water_bed_mpi stopped at its checkpoint" PROPERTIES
    FIXTURES_SETUP water_bed_mpi_half PROCESSORS 2 TIMEOUT 120 ENVIRONMENT "${_mpi_env}")
  add_test(NAME "programs: water_bed_mpi --restart continues it"
           COMMAND ${_mpirun} $<TARGET_FILE:water_bed_mpi> ${_wbm_opts} --end-time 0.01 --out ${_ex_work}/water_bed_mpi_cont
                   --restart ${_ex_work}/water_bed_mpi_cont/checkpoint)
  set_tests_properties("programs: water_bed_mpi --restart continues it" PROPERTIES
    FIXTURES_REQUIRED water_bed_mpi_half FIXTURES_SETUP water_bed_mpi_cont PROCESSORS 2 TIMEOUT 120 ENVIRONMENT "${_mpi_env}")
  add_test(NAME "programs: water_bed_mpi continued equals the straight run"
           COMMAND ${CMAKE_COMMAND} -E compare_files ${_ex_work}/water_bed_mpi/timeseries.csv
                   ${_ex_work}/water_bed_mpi_cont/timeseries.csv)
  set_tests_properties("programs: water_bed_mpi continued equals the straight run" PROPERTIES
    FIXTURES_REQUIRED "water_bed_mpi_run;water_bed_mpi_cont")
  add_test(NAME "programs: water_bed_mpi --restart with other physics is refused"
           COMMAND ${_mpirun} $<TARGET_FILE:water_bed_mpi> ${_wbm_opts} --end-time 0.01 --us-over-umf 2
                   --out ${_ex_work}/water_bed_mpi_other --restart ${_ex_work}/water_bed_mpi_cont/checkpoint)
  set_tests_properties("programs: water_bed_mpi --restart with other physics is refused" PROPERTIES
    FIXTURES_REQUIRED water_bed_mpi_cont PROCESSORS 2 TIMEOUT 60 ENVIRONMENT "${_mpi_env}"
    PASS_REGULAR_EXPRESSION "error: --restart: the run was started with no other option and this one gives --us-over-umf=2")
  add_test(NAME "programs: water_bed_mpi refuses a decomposition of another rank count"
           COMMAND ${_mpirun} $<TARGET_FILE:water_bed_mpi> ${_wbm_opts} --end-time 0.01 --decomposition 1,1,3
                   --out ${_ex_work}/water_bed_mpi_bad)
  set_tests_properties("programs: water_bed_mpi refuses a decomposition of another rank count" PROPERTIES
    PROCESSORS 2 TIMEOUT 60 ENVIRONMENT "${_mpi_env}"
    PASS_REGULAR_EXPRESSION "error: --decomposition 1,1,3 makes 3 blocks, but the run has 2 ranks")
endif()

# The shipped case files (examples/cases/): each passes every check of its program.
file(GLOB _cases CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cases/*.toml)
foreach(_case IN LISTS _cases)
  get_filename_component(_case_name ${_case} NAME)
  set(_case_program water_bed)
  if(_case_name MATCHES "air")
    set(_case_program air_bed)
  endif()
  add_test(NAME "programs: case file examples/cases/${_case_name} passes ${_case_program}'s checks"
           COMMAND ${_case_program} --case ${_case} --dry-run)
  set_tests_properties("programs: case file examples/cases/${_case_name} passes ${_case_program}'s checks"
    PROPERTIES PASS_REGULAR_EXPRESSION "options checked")
endforeach()

# first_bed: the smallest complete program (docs/guide.md). Its bed, fluidized at 3 Umf, must
# carry its buoyant weight: the pressure drop over 0.05-0.1 s within [0.90, 1.05] of it (the
# shortfall is what a bed still expanding and the walls hold; 0.93 measured). Release only: under
# the sanitizers its settling and 0.1 s of flow take minutes, and water_bed covers the same code.
if(NOT GRAINFLOW_SANITIZE)
  add_test(NAME "programs: first_bed" COMMAND first_bed 0.1)
  set_tests_properties("programs: first_bed" PROPERTIES TIMEOUT 120 ENVIRONMENT "OMP_NUM_THREADS=1"
                       PASS_REGULAR_EXPRESSION "\\((0\\.9[0-9]*|1\\.0[0-4][0-9]*) of it\\)")
endif()

# The coupling's run-time choices reach the model and the summary.
add_test(NAME "programs: water_bed coupling choices" COMMAND water_bed ${_run_opts} --no-analyse
         --void-fraction-rate off --fluid-sampling trilinear --difelice-reynolds interstitial --out ${_ex_work}/choices)
set_tests_properties("programs: water_bed coupling choices" PROPERTIES FIXTURES_SETUP choices_run TIMEOUT 60)
add_test(NAME "programs: water_bed coupling choices in the summary" COMMAND ${CMAKE_COMMAND} -E cat ${_ex_work}/choices/summary.json)
set_tests_properties("programs: water_bed coupling choices in the summary" PROPERTIES FIXTURES_REQUIRED choices_run
  PASS_REGULAR_EXPRESSION "\"drag_closure\": \"difelice\",[ \n]*\"difelice_reynolds\": \"interstitial\",[ \n]*\"void_fraction_rate\": \"off\",[ \n]*\"fluid_sampling\": \"trilinear\"")
add_test(NAME "programs: water_bed refuses --difelice-reynolds with another closure"
         COMMAND water_bed ${_run_opts} --drag beetstra --difelice-reynolds interstitial --dry-run)
set_tests_properties("programs: water_bed refuses --difelice-reynolds with another closure" PROPERTIES
  PASS_REGULAR_EXPRESSION "applies to --drag difelice only")

# Every choice of the model from the command line (contact and rolling laws, the normal-force
# clamp, the d af/dt form, the fluid sampling, Di Felice's Reynolds number, every closure and
# scheme): each run records its choice, and each changes the bed: a run of 0.02 s (the lattice
# reaches the floor and starts to collapse) differs from the study's in its time
# series. The direction of each effect is tested on the library's parts (tests/dem: rolling
# resistance decelerates a rolling sphere at 5/7 mu_r g; tests/drag: each closure's formula).
# A build with GRAINFLOW_PROGRAM_MODELS=study (the sanitizer tests': its programs have the study's
# model only) tests instead that another model is refused, naming the build option.
if(GRAINFLOW_PROGRAM_MODELS STREQUAL "study")
  add_test(NAME "programs: a study-models build refuses another closure, naming the build option"
           COMMAND water_bed ${_run_opts} --drag beetstra --dry-run)
  set_tests_properties("programs: a study-models build refuses another closure, naming the build option" PROPERTIES
    PASS_REGULAR_EXPRESSION "is built with the study's model only .*-DGRAINFLOW_PROGRAM_MODELS=all")
else()
set(_law_opts --packing ${_packing} --end-time 0.02 --write-every 0.02 --threads 1 --no-analyse)
add_test(NAME "programs: choice: the study's" COMMAND water_bed ${_law_opts} --out ${_ex_work}/law_study)
set_tests_properties("programs: choice: the study's" PROPERTIES FIXTURES_SETUP law_study TIMEOUT 120)
foreach(_law IN ITEMS "lsd|--contact+linear-spring-dashpot|contact_law.: .linear-spring-dashpot"
                      "rolling_none|--rolling+none|rolling_resistance.: .none"
                      "epsd|--rolling+epsd|rolling_resistance.: .epsd"
                      "clamp|--normal-force-clamp|normal_force_clamp.: true"
                      "rate_off|--void-fraction-rate+off|void_fraction_rate.: .off"
                      "rate_direct|--void-fraction-rate+direct|void_fraction_rate.: .direct"
                      "trilinear|--fluid-sampling+trilinear|fluid_sampling.: .trilinear"
                      "interstitial|--difelice-reynolds+interstitial|difelice_reynolds.: .interstitial"
                      "ergun|--drag+ergun-wen-yu|drag_closure.: .ergun-wen-yu"
                      "gidaspow|--drag+huilin-gidaspow|drag_closure.: .huilin-gidaspow"
                      "beetstra|--drag+beetstra|drag_closure.: .beetstra"
                      "koch_hill|--drag+koch-hill|drag_closure.: .koch-hill"
                      "rong|--drag+rong|drag_closure.: .rong"
                      "syamlal|--drag+syamlal-obrien|drag_closure.: .syamlal-obrien"
                      "centre|--void-fraction+centre|void_fraction_scheme.: .centre"
                      "spread|--void-fraction+spread+--spread-above+0|void_fraction_scheme.: .spread"
                      "eigen_cg|--pressure-solver+eigen-cg|pressure_solver.: .eigen-cg")
  string(REPLACE "|" ";" _law "${_law}")
  list(GET _law 0 _tag)
  list(GET _law 1 _args)
  list(GET _law 2 _key)
  string(REPLACE "+" " " _name "${_args}")
  string(REPLACE "+" ";" _args "${_args}")
  add_test(NAME "programs: choice: ${_name}" COMMAND water_bed ${_law_opts} ${_args} --out ${_ex_work}/law_${_tag})
  set_tests_properties("programs: choice: ${_name}" PROPERTIES FIXTURES_SETUP law_${_tag} TIMEOUT 120)
  add_test(NAME "programs: choice: ${_name} is in the summary"
           COMMAND ${CMAKE_COMMAND} -E cat ${_ex_work}/law_${_tag}/summary.json)
  set_tests_properties("programs: choice: ${_name} is in the summary" PROPERTIES
    FIXTURES_REQUIRED law_${_tag} PASS_REGULAR_EXPRESSION "${_key}")
  # compare_files fails when the files differ: the law must change the time series.
  add_test(NAME "programs: choice: ${_name} changes the bed"
           COMMAND ${CMAKE_COMMAND} -E compare_files ${_ex_work}/law_${_tag}/timeseries.csv ${_ex_work}/law_study/timeseries.csv)
  set_tests_properties("programs: choice: ${_name} changes the bed" PROPERTIES
    FIXTURES_REQUIRED "law_${_tag};law_study" WILL_FAIL TRUE)
endforeach()
add_test(NAME "programs: choice: refused, another contact law with a closure it is not built with"
         COMMAND water_bed ${_run_opts} --contact linear-spring-dashpot --drag beetstra --dry-run)
set_tests_properties("programs: choice: refused, another contact law with a closure it is not built with" PROPERTIES
  PASS_REGULAR_EXPRESSION "is built with --drag difelice only")
add_test(NAME "programs: choice: refused, Eigen's CG with a scheme it is not built with"
         COMMAND water_bed ${_run_opts} --pressure-solver eigen-cg --void-fraction centre --dry-run)
set_tests_properties("programs: choice: refused, Eigen's CG with a scheme it is not built with" PROPERTIES
  PASS_REGULAR_EXPRESSION "--pressure-solver eigen-cg is built with the study's model only")
endif()
