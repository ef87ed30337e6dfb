% A maze of three turns (sp scene for issue 5: multi-segment removals).
%
% base_1 is a block 10 x 12 x 4 (x, y, z) with a closed tunnel of cross-section 2 x 2 in its middle
% layer (z 1..3):
%   leg 1 along x: x 1..9, y 1..3 (peg_1 starts at its far end, x 7.25..8.75);
%   leg 2 along y: x 1..3, y 1..11, a dead end at the top (y = 11) beyond the junction with leg 3;
%   leg 3 along x: x 1..9, y 6..8;
%   leg 4 along y: x 7..9, y 6..12, open on the top face y = 12.
% peg_1 (1.5 x 1.5 x 1.5) rests on the floor of leg 1. Its way out is -x, +y (turning at the side
% opening of leg 3, not at the dead end), +x, +y: three turns. The axis-path planner finds the turn
% at leg 3 as a side opening along its slide up leg 2; OMPL finds it by sampling.
%
%   sp plan scenes/maze.sp --planner straight,axis-path
%   sp plan scenes/maze.sp --planner rrtconnect

partlist([peg_1, base_1]).
units(cm).
peg_1(lexsolid(curve_1, 0.0, 0.0, 1.5)).
curve_1(polygon([line_1, line_2, line_3, line_4])).
line_1(start(7.25, 1.0, 1.25), end(8.75, 1.0, 1.25)).
line_2(start(8.75, 1.0, 1.25), end(8.75, 2.5, 1.25)).
line_3(start(8.75, 2.5, 1.25), end(7.25, 2.5, 1.25)).
line_4(start(7.25, 2.5, 1.25), end(7.25, 1.0, 1.25)).
base_1(difference(subpart_1, subpart_2)).
subpart_1(difference(subpart_3, subpart_4)).
subpart_3(difference(subpart_5, subpart_6)).
subpart_5(difference(subpart_7, subpart_8)).
subpart_7(lexsolid(curve_2, 0.0, 0.0, 4.0)).
curve_2(polygon([line_5, line_6, line_7, line_8])).
line_5(start(0.0, 0.0, 0.0), end(10.0, 0.0, 0.0)).
line_6(start(10.0, 0.0, 0.0), end(10.0, 12.0, 0.0)).
line_7(start(10.0, 12.0, 0.0), end(0.0, 12.0, 0.0)).
line_8(start(0.0, 12.0, 0.0), end(0.0, 0.0, 0.0)).
subpart_8(lexsolid(curve_3, 0.0, 0.0, 2.0)).
curve_3(polygon([line_9, line_10, line_11, line_12])).
line_9(start(1.0, 1.0, 1.0), end(9.0, 1.0, 1.0)).
line_10(start(9.0, 1.0, 1.0), end(9.0, 3.0, 1.0)).
line_11(start(9.0, 3.0, 1.0), end(1.0, 3.0, 1.0)).
line_12(start(1.0, 3.0, 1.0), end(1.0, 1.0, 1.0)).
subpart_6(lexsolid(curve_4, 0.0, 0.0, 2.0)).
curve_4(polygon([line_13, line_14, line_15, line_16])).
line_13(start(1.0, 1.0, 1.0), end(3.0, 1.0, 1.0)).
line_14(start(3.0, 1.0, 1.0), end(3.0, 11.0, 1.0)).
line_15(start(3.0, 11.0, 1.0), end(1.0, 11.0, 1.0)).
line_16(start(1.0, 11.0, 1.0), end(1.0, 1.0, 1.0)).
subpart_4(lexsolid(curve_5, 0.0, 0.0, 2.0)).
curve_5(polygon([line_17, line_18, line_19, line_20])).
line_17(start(1.0, 6.0, 1.0), end(9.0, 6.0, 1.0)).
line_18(start(9.0, 6.0, 1.0), end(9.0, 8.0, 1.0)).
line_19(start(9.0, 8.0, 1.0), end(1.0, 8.0, 1.0)).
line_20(start(1.0, 8.0, 1.0), end(1.0, 6.0, 1.0)).
subpart_2(lexsolid(curve_6, 0.0, 0.0, 2.0)).
curve_6(polygon([line_21, line_22, line_23, line_24])).
line_21(start(7.0, 6.0, 1.0), end(9.0, 6.0, 1.0)).
line_22(start(9.0, 6.0, 1.0), end(9.0, 12.5, 1.0)).
line_23(start(9.0, 12.5, 1.0), end(7.0, 12.5, 1.0)).
line_24(start(7.0, 12.5, 1.0), end(7.0, 6.0, 1.0)).
