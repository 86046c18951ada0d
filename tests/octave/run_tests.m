% The Octave interface against the CLI (run by CTest, docs/octave.md). Variables set by the
% caller: sense_work (a scratch folder, emptied here), sense_source (the repository),
% sense_engine (sense-engine).
confirm_recursive_rmdir(false);
if exist(sense_work, 'dir')
  rmdir(sense_work, 's');
end
mkdir(sense_work);
failures = 0;
function check(ok, what)
  if ~ok
    error('test:failed', 'FAILED: %s', what);
  end
end

% The example: the robot's closed loop visits both targets in every run (it makes the controller).
out = fullfile(sense_work, 'robot');
source(fullfile(sense_source, 'examples', 'octave', 'robot.m'));
check(exist(fullfile(out, 'robot.svg'), 'file') == 2, 'the example draws its picture');
c = sense_load(fullfile(out, 'controller.sense'));
check(strcmp(c.spec, 'generalized_recurrence') && c.modes == 2, 'sense_load reads the controller');
check(isequal(c.columns, {'x1[0]', 'x1[1]', 'x2[0]', 'x2[1]', 'u1[0]', 'u1[1]', 'u2[0]', 'u2[1]'}), 'columns');
check(isequal(size(c.inputs), [9 2]), 'the input grid');

% sense_actions equals `explore --states` on random states (half of them near the domain).
rand('seed', 3);
K = 500;
x1 = floor(rand(K, 2) * 64);
x2 = min(max(x1 + floor(rand(K, 2) * 3) - 1, 0), 63);
x2(rand(K, 1) < 0.3, :) = NaN;
u = floor(rand(K, 4) * 3) - 1;
states = [x1 x2 u];
fid = fopen(fullfile(sense_work, 'states.txt'), 'w');
for k = 1:K
  s = states(k, :);
  if isnan(s(3))
    x2text = 'q';
  else
    x2text = sprintf('%d,%d', s(3), s(4));
  end
  fprintf(fid, '%d,%d/%s/%d,%d/%d,%d\n', s(1), s(2), x2text, s(5), s(6), s(7), s(8));
end
fclose(fid);
[status, text] = system(sprintf('"%s" --json explore "%s" --states "%s"', sense_engine, c.file, fullfile(sense_work, 'states.txt')));
check(status == 0, 'explore --states');
expected = jsondecode(text);
[A, inside] = sense_actions(c, states);
check(isequal(size(A), [K 9]) && islogical(A), 'a batch gives the admissible matrix');
check(sum(inside) > 50 && sum(inside) < K, 'both kinds of states are checked');
for k = 1:K
  e = expected(k);
  if iscell(e), e = e{1}; end
  check(inside(k) == e.in_domain, sprintf('in_domain of state %d', k));
  got = sortrows(c.inputs(A(k, :), :));
  if isempty(e.actions)
    want = zeros(0, 2);
  else
    want = sortrows(reshape(e.actions, [], 2));
  end
  check(isequal(got, want), sprintf('actions of state %d', k));
  if inside(k)
    check(isequal(sortrows(sense_actions(c, states(k, :))), want), sprintf('one state %d', k));
  end
end

% Bad input: one error whose identifier names the category and whose message is the CLI's.
try
  sense_load(fullfile(sense_work, 'missing.sense'));
  check(false, 'a missing file is refused');
catch err
  check(strcmp(err.identifier, 'sense:input'), ['identifier: ' err.identifier]);
  check(~isempty(strfind(err.message, 'missing.sense'' does not exist')), ['message: ' err.message]);
end
try
  sense_actions(c, zeros(3, 5));
  check(false, 'wrong columns are refused');
catch err
  check(strcmp(err.identifier, 'sense:usage') && ~isempty(strfind(err.message, 'rows of 8 values')), err.message);
end
try
  sense_simulate(c, 'runs', 2, 'no_such_option', 1);
  check(false, 'an unknown option is refused');
catch err
  check(strcmp(err.identifier, 'sense:usage') && ~isempty(strfind(err.message, 'no_such_option')), err.message);
end
r = sense_simulate(c, 'runs', 3, 'seed', 9, 'keep', 1);
check(numel(r.runs) == 3 && isempty(r.runs(2).state) && size(r.runs(1).state, 2) == 2, 'runs and keep');
check(r.violations == 0 && strcmp(r.policy, 'random'), 'the summary');
% sense_step is the remote controller simulate runs: fed the packets of a simulated run, it sends its actions.
r = sense_simulate(c, 'runs', 1, 'seed', 5, 'policy', 'first');
run1 = r.runs(1);
id = sense_step(c);
pending = [];
for k = 1:run1.length
  if ~isnan(run1.sensor_delay(k))
    pending(end + 1) = k - 1;
  end
  arrived = pending(pending + run1.sensor_delay(pending + 1)' <= k - 1 + 1e-9);
  pending = setdiff(pending, arrived);
  P = [arrived(:), run1.state(arrived + 1, :)];
  [u, info] = sense_step(id, P);
  check(isequal(u, run1.action(k, :)), sprintf('sense_step at step %d: %s', k - 1, info.why));
  check(info.mode == run1.mode(k), sprintf('mode at step %d', k - 1));
end
sense_step(id, 'close');
try
  sense_step(id, []);
  check(false, 'a closed remote controller is refused');
catch err
  check(strcmp(err.identifier, 'sense:usage'), err.message);
end
printf('octave: all checks passed\n');
