% The robot example's closed loop from Octave (docs/octave.md).
%
%   octave-cli --no-history --eval "addpath('build/release/octave'); out = 'robot-octave'; source('examples/octave/robot.m')"
%
% Makes the controller with `sense-engine run` unless OUT already holds one, simulates ten
% runs behind the (2,2) network, checks that every run visits both targets without a
% violation, and draws the first run into OUT/robot.svg (and on screen when there is one).
if ~exist('out', 'var')
  out = 'robot-octave';
end
here = fileparts(mfilename('fullpath'));
controller = fullfile(out, 'controller.sense');
if ~exist(controller, 'file')
  status = system(sprintf('sense-engine -q run "%s" -o "%s"', fullfile(here, '..', 'robot.toml'), out));
  if status ~= 0
    error('robot:run', 'sense-engine run failed');
  end
end

c = sense_load(controller);
printf('%s controller, rule %s, %d modes, %d winning states\n', c.spec, c.rule, c.modes, c.domain_size);
start = [10 10 NaN NaN 1 1 1 1];   % x1 = (10, 10), no measurement yet (x2 = q), u0 = (1, 1)
A = sense_actions(c, start);
printf('actions at the initial state: %s\n', mat2str(A));

r = sense_simulate(c, 'runs', 10, 'seed', 1);
printf('%d runs, %d steps, %d violations\n', numel(r.runs), r.steps, r.violations);
printf('targets reached: T1 %d and T2 %d times in every run\n', r.visits.T1, r.visits.T2);
if r.violations > 0 || r.visits.T1 < 1 || r.visits.T2 < 1
  error('robot:loop', 'the closed loop failed');
end

% The first run as a picture: an SVG file a browser opens, without a graphics toolkit.
x = r.runs(1).state;
scale = 10;
fid = fopen(fullfile(out, 'robot.svg'), 'w');
fprintf(fid, '<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d">\n', 64 * scale, 64 * scale);
fprintf(fid, '<rect width="100%%" height="100%%" fill="white" stroke="black"/>\n');
fprintf(fid, '<polyline fill="none" stroke="black" points="%s"/>\n', ...
        sprintf('%.1f,%.1f ', [(x(:, 1) + 0.5) * scale, (63.5 - x(:, 2)) * scale]'));
fprintf(fid, '<circle cx="%.1f" cy="%.1f" r="5" fill="red"/>\n</svg>\n', (x(1, 1) + 0.5) * scale, (63.5 - x(1, 2)) * scale);
fclose(fid);
printf('picture: %s\n', fullfile(out, 'robot.svg'));
if ~isempty(getenv('DISPLAY'))
  plot(x(:, 1), x(:, 2), '-k', x(1, 1), x(1, 2), 'or');
  axis([0 63 0 63]);
  title('robot: the first simulated run');
end
