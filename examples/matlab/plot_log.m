% plot_log.m — load a softshape run log exported with
%   softshape export run.csv --mat run.mat
% and plot the bending coordinates against their references. Runs in MATLAB and in Octave:
%   octave --no-gui --eval "plot_log('run.mat')"
function plot_log(mat_file)
  if nargin < 1
    mat_file = 'run.mat';
  end
  data = load(mat_file);
  log = data.log;                      % one field per column, plus columns, units, meta
  fprintf('%s: robot %s, %d samples, %d columns\n', mat_file, log.meta.robot, ...
          numel(log.t), numel(log.columns));
  figure;
  hold on;
  names = log.columns;
  for k = 1:numel(names)
    name = names{k};
    if strncmp(name, 'q_', 2) && ~strncmp(name, 'q_est_', 6) && ...
       (numel(name) > 3 && ~strcmp(name(end-2:end), '_dL'))
      plot(log.t, log.(name), 'DisplayName', strrep(name, '_', '\_'));
      ref = ['ref_' name(3:end)];
      if isfield(log, ref)
        plot(log.t, log.(ref), '--', 'DisplayName', strrep(ref, '_', '\_'));
      end
    end
  end
  xlabel(sprintf('t [%s]', log.units{1}));
  ylabel('bending \Delta [rad]');
  legend('show');
  grid on;
  title(sprintf('%s, %s', log.meta.robot, log.meta.controller));
end
