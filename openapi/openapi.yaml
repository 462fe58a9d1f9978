openapi: 3.1.0
info:
  title: ECASO planning service
  version: 0.1.0
  summary: Chance-constrained collision avoidance for UAV fleets, flown in simulation.
  description: |
    POST a scenario (UAV starts, targets, radii, GPS sigma, epsilon, V_max) and get back the
    flown trajectories and the paper's metrics. Each step the service takes a GPS fix per UAV,
    filters it with a constant-velocity Kalman filter and plans every UAV's velocity so that each
    pair's collision probability stays below epsilon.

    Units are SI throughout: metres (m), seconds (s), metres per second (m/s). Solver timings are
    milliseconds (ms) of wall time and are the only fields that differ between two runs of the
    same scenario and seed.

    Every error is an RFC 9457 problem document (`application/problem+json`) whose `errors`
    array names every bad field, e.g. `uavs[3].sigma`.

    Limits are the server's defaults and can be changed when it starts (`ecaso serve --help`):
    at most 256 UAVs (`--max-uavs`), `max_steps` at most 20000 (`--max-steps`), request bodies
    of at most 1 MiB whatever their transfer encoding (`--max-body`), 30 s of wall time per
    mission (`--timeout`), 16 missions admitted at once (`--queue`), and solver budgets of at
    most 30 s for `planner.step_time_limit` (`--max-step-time`), 1000 for `planner.node_limit`
    (`--max-node-limit`), 10000 for `planner.tree_iteration_limit` (`--max-tree-iterations`),
    both checked for `miqp` only, the method that spends them, and 3000 for
    `planner.max_iterations` (`--max-ipopt-iterations`); a scenario beyond a cap is a 422 naming
    the field.

    Connections, on any path: a request's headers and body must arrive within 10 s of its first
    byte (`--request-timeout`, else 408 and the connection closes), a response is written within
    10 s (`--write-timeout`), an idle connection is closed after 2 s (`--keep-alive`), and at
    1024 open connections (`--max-connections`) a new one is admitted by closing the oldest idle
    connection; with none idle it is answered 503 (`urn:ecaso:problem:too-many-connections`,
    `Retry-After: 1`) and closed. A request line (method, path and query) over 8192 bytes is 414.
    A Content-Length that is not one decimal number (copies that disagree included) or comes
    with Transfer-Encoding is 400. A request refused before its body is read closes the
    connection after the answer; the service reads and discards the rest of the body first, so
    that a client that sends its whole body before reading still reads the answer.

    Mission results waiting for clients that read them slowly are held in memory up to 256 MiB
    (`--max-held-responses`); at the cap new missions are answered 503
    (`urn:ecaso:problem:results-unread`) with `Retry-After`.
  license:
    name: MIT
    identifier: MIT
servers:
  - url: http://127.0.0.1:8080
    description: A local `ecaso serve` with its default host and port.
# The service has no authentication: it binds to loopback by default, and a deployment that
# exposes it puts it behind its own gateway.
security: []
tags:
  - name: missions
    description: Fly a whole mission in simulation.
  - name: safety
    description: The chance constraint's safety distance.
  - name: sessions
    description: Live control, step by step. GPS fixes in, velocity commands out.
  - name: operations
    description: Health, metrics and this document.
paths:
  /v1/missions:
    post:
      tags: [missions]
      operationId: flyMission
      summary: Fly a scenario and return its result.
      description: |
        Runs the whole mission: GPS fix, Kalman filter, plan, true motion, step by step, until
        every UAV has arrived (`completed`), `max_steps` is reached (`max_steps`), no UAV makes
        progress towards its target for `stall_steps` steps (`deadlock`), or the mission's wall-time budget (server option
        `--timeout`, default 30 s) runs out between two steps (`timeout`, still a 200 carrying
        what was flown). A mission still inside one planning step `--kill-grace` (default 2 s)
        after that budget is stopped and answered 504: the deadline holds inside a step too.

        The JSON result is byte-for-byte the document `ecaso run` writes for the same scenario
        and seed, apart from `metrics.solver.total_ms`, `p50_ms` and `max_ms`.

        With `Accept: image/png` the response is instead a PNG picture of the paths, rendered
        offscreen; `?include=image` keeps the JSON and adds the same picture as
        `image_png_base64`. The render query parameters shape the picture in both cases.

        A scenario with `frame` gives its positions as [lon, lat] in degrees; the mission flies
        in local east-north metres and its result gives positions in [lon, lat] again (distances
        and velocities stay m and m/s). Such a scenario may ask for `Accept:
        application/geo+json`: an RFC 7946 FeatureCollection of the true paths and collisions.
        A scenario without `frame` that asks for it gets 406, as GeoJSON coordinates are WGS84.

        Missions fly in parallel in worker processes (`--mission-workers`, default the number of
        cores), taken from a bounded first-in first-out queue (server option `--queue`, default
        16, counting missions flying and waiting); when it is full the answer is 503 with
        `Retry-After`. A worker that dies during a mission gets that mission answered 503
        (`urn:ecaso:problem:worker-lost`, retry) and is replaced. After SIGTERM a mission in
        flight is answered with its result, or, once `--shutdown-grace` has passed, cut short at
        its next step (200, `timeout`), or, if it is still inside a step `--kill-grace` later, 503
        (`urn:ecaso:problem:shutting-down`).
      parameters:
        - $ref: '#/components/parameters/Include'
        - $ref: '#/components/parameters/Width'
        - $ref: '#/components/parameters/Height'
        - $ref: '#/components/parameters/ShowGps'
        - $ref: '#/components/parameters/ShowEstimates'
        - $ref: '#/components/parameters/ShowSafety'
        - $ref: '#/components/parameters/Background'
        - $ref: '#/components/parameters/View'
        - $ref: '#/components/parameters/Focus'
        - $ref: '#/components/parameters/Window'
        - $ref: '#/components/parameters/Frames'
        - $ref: '#/components/parameters/FrameMs'
        - $ref: '#/components/parameters/Trail'
        - name: Accept
          in: header
          required: false
          description: |
            `application/json` (the default when absent) for the result document, `image/png` for
            the picture, `application/geo+json` for a GeoJSON FeatureCollection (scenarios with
            `frame` only; 406 otherwise), `image/gif` for the animation (frame by frame: UAVs as dots
            with half their required distance as a ring, trails, the time, close pairs lit; `width`
            and `height` at most 2048; without `frames`, the most frames up to 600 whose worst-case bytes,
            12 bits a pixel a frame, fit `--max-response`; with `frames`, refused with 422 naming
            `frames` when they do not fit). Among equal q-values an explicitly
            named type beats a wildcard, and JSON beats PNG, which beats GeoJSON, which beats GIF.
            `text/html` gives a self-contained replay page (inline script, no network request: a
            canvas player with play, pause, slider, speed and hover). An Accept that allows none
            gets 406.
          schema:
            type: string
            default: application/json
          example: image/png
      requestBody:
        required: true
        description: The scenario. Every key but `uavs` has a default; unknown keys are rejected.
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/Scenario'
            examples:
              paper8:
                $ref: '#/components/examples/PaperScenario'
              headOn:
                $ref: '#/components/examples/HeadOnScenario'
      responses:
        '200':
          description: The flown mission. `status` says how it ended; a `timeout` is still a 200.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/MissionResult'
              examples:
                headOn:
                  $ref: '#/components/examples/HeadOnResult'
            image/png:
              schema:
                type: string
                contentMediaType: image/png
                description: An 8-bit RGB PNG of the paths, `width` x `height` pixels.
            application/geo+json:
              schema:
                $ref: '#/components/schemas/MissionGeoJson'
            image/gif:
              schema:
                type: string
                contentMediaType: image/gif
                description: An animated GIF of the mission, one frame per step up to `frames`, `width` x `height` pixels.
            text/html:
              schema:
                type: string
                description: The replay page, UTF-8, self-contained.
        '400':
          $ref: '#/components/responses/MalformedJson'
        '404':
          $ref: '#/components/responses/NotFound'
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
        '406':
          $ref: '#/components/responses/NotAcceptable'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '414':
          $ref: '#/components/responses/UriTooLong'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/InvalidScenario'
        '503':
          $ref: '#/components/responses/QueueFull'
        '504':
          $ref: '#/components/responses/MissionDeadline'
        default:
          $ref: '#/components/responses/InternalError'
  /v1/safety-distance:
    post:
      tags: [safety]
      operationId: computeSafetyDistance
      summary: The safety distance lambda of a pair of UAVs.
      description: |
        lambda is the mean separation at which the pair's collision probability equals epsilon:
        the root of 1 - Q_1(lambda / s, d_th / s) = epsilon, with s the per-axis sigma of the
        relative position (Eq. 17, corrected, as in Fig. 3). When epsilon is at least
        `p_at_zero`, the risk with both means at the same point, any separation meets it: then
        `has_root` is false, lambda is 0 and the planner keeps d_th.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SafetyDistanceRequest'
            examples:
              paper:
                summary: The paper's Fig. 3 point, sigma 1 m for both UAVs
                value:
                  epsilon: 0.01
                  sigma: [1.0, 1.0]
                  d_th: 1.0
              oneSigma:
                summary: One number means both UAVs have that sigma
                value:
                  epsilon: 0.05
                  sigma: 0.5
                  d_th: 1.0
      responses:
        '200':
          description: lambda, the relative sigma and the risk with the means together.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SafetyDistance'
              examples:
                paper:
                  value:
                    lambda: 3.7362570177765697
                    sigma_rel: 1.4142135623730951
                    p_at_zero: 0.2211992169285951
                    has_root: true
        '400':
          $ref: '#/components/responses/MalformedJson'
        '404':
          $ref: '#/components/responses/NotFound'
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '414':
          $ref: '#/components/responses/UriTooLong'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/InvalidSafetyRequest'
        default:
          $ref: '#/components/responses/InternalError'
  /v1/health:
    get:
      tags: [operations]
      operationId: health
      summary: Liveness; answered without waiting behind missions.
      responses:
        '200':
          description: The service is up.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
              examples:
                ok:
                  value:
                    status: ok
                    version: 0.1.0
        '404':
          $ref: '#/components/responses/NotFound'
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
        default:
          $ref: '#/components/responses/InternalError'
  /v1/openapi.yaml:
    get:
      tags: [operations]
      operationId: openapi
      summary: This document, as embedded in the binary at build time.
      responses:
        '200':
          description: The OpenAPI 3.1 document of this service.
          content:
            application/yaml:
              schema:
                type: string
                description: YAML text.
        '404':
          $ref: '#/components/responses/NotFound'
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
        default:
          $ref: '#/components/responses/InternalError'
  /metrics:
    get:
      tags: [operations]
      operationId: metrics
      summary: Prometheus metrics, text exposition format 0.0.4.
      description: |
        - `ecaso_http_requests_total{route,method,status}`: requests answered. `route` is one of
          this document's paths, or `unmatched`.
        - `ecaso_http_request_duration_seconds{route}`: latency histogram, s.
        - `ecaso_missions_total{status}`: missions flown, by result status.
        - `ecaso_missions_rejected_total`: missions refused with 503.
        - `ecaso_missions_queued`, `ecaso_missions_running`: the mission queue now.
        - `ecaso_solver_seconds_total`, `ecaso_solver_solves_total`,
          `ecaso_solver_failures_total`: per-step solver wall time, solves, and solves that fell
          back.
        - `ecaso_sessions_active`, `ecaso_sessions_created_total`,
          `ecaso_sessions_ended_total{reason="deleted"|"expired"|"lost"}`, `ecaso_sessions_rejected_total`:
          live control sessions.
        - `ecaso_session_steps_total{outcome="answered"|"replayed"|"out_of_order"|"already_answered"|"invalid"|"busy"}`:
          session step requests.
      responses:
        '200':
          description: Counters, gauges and histograms.
          content:
            text/plain:
              schema:
                type: string
                description: Prometheus text exposition format, version 0.0.4.
              example: |
                # HELP ecaso_missions_total Missions flown, by result status.
                # TYPE ecaso_missions_total counter
                ecaso_missions_total{status="completed"} 12
        '404':
          $ref: '#/components/responses/NotFound'
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
        default:
          $ref: '#/components/responses/InternalError'
  /v1/sessions:
    post:
      tags: [sessions]
      operationId: createSession
      summary: Open a live control session for a fleet.
      description: |
        A ground controller's loop, step by step: every tau the client sends each UAV's GPS fix
        and gets back each UAV's commanded velocity. The body is the fleet (the scenario's UAV
        specs without true starts: each UAV's first fix initialises its Kalman filter) and the
        scenario's epsilon, tau, arrival tolerance, stall steps, arrival priority, planner and
        filter settings, with the scenario's defaults (planner `qp`, process noise 0), each
        checked as a scenario's. Every answer's `status` says whether the fleet is `flying`, has
        `completed`, or is in a `deadlock` by the stall rule that ends a mission.

        Sessions survive a restart or a crash of the service: each accepted create, step and
        patch is committed to the session store (`--session-store`, default `ecaso-sessions.db`)
        before it is answered, and the first request naming a session after a restart rebuilds
        it by replaying its log, so its later answers are those of an uninterrupted run (that
        request waits for the replay). With `--session-store none` sessions live in memory only
        and a restart loses them (requests for them then get 404). A session without a request for the server's idle TTL (`--session-ttl`,
        default 300 s) is deleted. At most `--max-sessions` (default 64) are open at once;
        beyond that the answer is 429 with `Retry-After`, the seconds until the least recently
        used session expires.

        Each session lives in a worker process of its own. A call on it may take at most its
        `planner.step_time_limit` (capped by `--max-step-time`, as for missions) plus
        `--kill-grace`, and its worker may hold at most `--max-worker-memory`: past either the
        worker is stopped, the call is answered 504 or 503 (`memory-limit`) and not applied, and
        the session ends with its worker (its id then gets 404).
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SessionCreate'
            examples:
              headOn:
                value:
                  tau: 1.0
                  planner:
                    method: linearized
                  uavs:
                    - id: A
                      target: [60, 0]
                    - id: B
                      target: [0, 0]
      responses:
        '201':
          description: The session, ready for step 0.
          headers:
            Location:
              description: The session's path, /v1/sessions/{id}.
              schema:
                type: string
                examples: [/v1/sessions/6f1c0e2a9b7d4c3e8a5f0d1b2c3e4f5a]
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SessionState'
        '400':
          $ref: '#/components/responses/MalformedJson'
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/InvalidSessionRequest'
        '429':
          $ref: '#/components/responses/TooManySessions'
        '503':
          $ref: '#/components/responses/SessionWorkerUnavailable'
        '504':
          $ref: '#/components/responses/SessionCallDeadline'
        default:
          $ref: '#/components/responses/InternalError'
  /v1/sessions/{id}:
    get:
      tags: [sessions]
      operationId: getSession
      parameters:
        - $ref: '#/components/parameters/SessionId'
      summary: The session's settings, next step and every UAV's filter state.
      responses:
        '200':
          description: The session now.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SessionState'
        '404':
          $ref: '#/components/responses/SessionNotFound'
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
        '503':
          $ref: '#/components/responses/SessionWorkerUnavailable'
        '504':
          $ref: '#/components/responses/SessionCallDeadline'
        default:
          $ref: '#/components/responses/InternalError'
    patch:
      tags: [sessions]
      operationId: patchSession
      parameters:
        - $ref: '#/components/parameters/SessionId'
      summary: UAVs join or leave; targets change; obstacles come and go.
      description: |
        All or nothing: every field is checked first and a 422 changes nothing. `leave` goes
        first, so a joining UAV may reuse the id of one leaving in the same patch. A joining UAV
        waits for its first fix (state `awaiting_first_fix`), which the next step must include.
        A new target for an arrived UAV makes it fly again; its filter restarts from its next
        fix, which the next step must then include. `obstacles` removes, then adds (a
        temporary restriction): a UAV caught inside a new one leaves it by the shortest way out,
        and its answers say `escaping`.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SessionPatch'
            examples:
              swap:
                value:
                  leave: [B]
                  join:
                    - id: C
                      target: [30, 30]
                  targets:
                    - id: A
                      target: [0, 60]
              restriction:
                value:
                  obstacles:
                    add:
                      - name: TFR-1
                        circle: {center: [30, 0], radius: 8}
                        buffer: 2
                    remove: [crane]
      responses:
        '200':
          description: The session after the patch.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SessionState'
        '400':
          $ref: '#/components/responses/MalformedJson'
        '404':
          $ref: '#/components/responses/SessionNotFound'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/InvalidSessionRequest'
        '503':
          $ref: '#/components/responses/SessionWorkerUnavailable'
        '504':
          $ref: '#/components/responses/SessionCallDeadline'
        default:
          $ref: '#/components/responses/InternalError'
    delete:
      tags: [sessions]
      operationId: deleteSession
      parameters:
        - $ref: '#/components/parameters/SessionId'
      summary: End the session.
      responses:
        '204':
          description: Deleted; its id now gets 404.
        '404':
          $ref: '#/components/responses/SessionNotFound'
        default:
          $ref: '#/components/responses/InternalError'
  /v1/sessions/{id}/steps:
    post:
      tags: [sessions]
      operationId: stepSession
      parameters:
        - $ref: '#/components/parameters/SessionId'
      summary: This step's GPS fixes in, every active UAV's commanded velocity out.
      description: |
        `step` must be the next number (0 first). Resending the last step with the same body
        gets the same answer again, so a retry is safe; the last step with another body gets 409
        `urn:ecaso:problem:step-already-answered` (nothing is applied), and any other number 409
        `urn:ecaso:problem:conflict`.

        Each fix updates its UAV's filter. A UAV without a fix this step is predicted without an
        update (`fix: false`): its estimate moves by its last command and its position variance
        grows by the process noise, q tau^4 / 4 per axis (with q = 0, the paper's model, the UAV
        is taken to fly its command exactly and the variance stays). Fixes of arrived UAVs are
        accepted and not used.

        The answer lists every UAV active at the start of the step: its velocity for the next
        tau, its estimate and position covariance after the fix, and whether that command
        brings it within `arrival_tolerance` of its target (it then leaves the plan). It also
        lists the pairs whose separation constraint was in the problem, and the solver's status.
        Velocities and estimates are bit for bit those of `ecaso run` for the same fixes.

        In a 3D session each fix is [x, y, z] ([lon, lat, altitude] with `frame`; two numbers is
        a 422 naming `fixes[i].position`), and each command carries its climb rate
        (`velocity: [vx, vy, vz]`), its estimate's altitude and `altitude_variance`.

        Steps run in the session's own worker process, not in the mission queue, so they never
        wait for batch missions to finish. When too many steps are in flight at once the answer
        is 503 with `Retry-After` and the step is not applied. A step still running past its
        `step_time_limit` plus `--kill-grace` is stopped and answered 504; one whose worker
        grows past `--max-worker-memory` is stopped and answered 503 (`memory-limit`). Neither
        is applied, and the session ends with its worker.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/StepRequest'
            examples:
              first:
                value:
                  step: 0
                  fixes:
                    - id: A
                      position: [0.3, -0.2]
                    - id: B
                      position: [59.1, 0.4]
      responses:
        '200':
          description: The step's commands.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/StepAnswer'
        '400':
          $ref: '#/components/responses/MalformedJson'
        '404':
          $ref: '#/components/responses/SessionNotFound'
        '405':
          $ref: '#/components/responses/MethodNotAllowed'
        '409':
          $ref: '#/components/responses/StepConflict'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/InvalidSessionRequest'
        '503':
          $ref: '#/components/responses/StepsBusy'
        '504':
          $ref: '#/components/responses/SessionCallDeadline'
        default:
          $ref: '#/components/responses/InternalError'
components:
  parameters:
    SessionId:
      name: id
      in: path
      required: true
      description: The id from POST /v1/sessions (its `Location`).
      schema:
        type: string
        minLength: 1
      example: 6f1c0e2a9b7d4c3e8a5f0d1b2c3e4f5a
    Include:
      name: include
      in: query
      required: false
      description: '`image` adds `image_png_base64`, the PNG picture of the paths, to the JSON result.'
      schema:
        type: string
        enum: [image]
      example: image
    Width:
      name: width
      in: query
      required: false
      description: Picture width, pixels, 16 to 4096. Default 1024.
      schema:
        type: integer
        minimum: 16
        maximum: 4096
        default: 1024
      example: 800
    Height:
      name: height
      in: query
      required: false
      description: Picture height, pixels, 16 to 4096. Default 1024.
      schema:
        type: integer
        minimum: 16
        maximum: 4096
        default: 1024
      example: 800
    ShowGps:
      name: show_gps
      in: query
      required: false
      description: Draw the GPS fixes as faint dots. Default true.
      schema:
        type: boolean
        default: true
      example: false
    ShowEstimates:
      name: show_estimates
      in: query
      required: false
      description: Draw the filter estimates as a thin dashed line. Default true.
      schema:
        type: boolean
        default: true
      example: true
    ShowSafety:
      name: show_safety
      in: query
      required: false
      description: Draw lambda circles around the pair at the mission's closest approach. Default false.
      schema:
        type: boolean
        default: false
      example: true
    Background:
      name: background
      in: query
      required: false
      description: Picture background. Default light.
      schema:
        type: string
        enum: [light, dark]
        default: light
      example: dark
    View:
      name: view
      in: query
      required: false
      description: |
        `detail` draws each UAV in its own colour with a legend entry; `fleet` draws thin paths
        coloured by extra distance with a colour bar, and the near misses (pairs closer than their
        required distance), collisions and incursions on top; `auto` is fleet from 32 UAVs on, or
        when focus or window is given. Default auto. A 3D scenario's paths are coloured by
        altitude in both, with a side panel of altitude against distance flown.
      schema:
        type: string
        enum: [auto, detail, fleet]
        default: auto
      example: fleet
    Frames:
      name: frames
      in: query
      required: false
      description: Accept image/gif only. At most this many frames; longer missions are sampled evenly. Default 600, lowered to the most that fit --max-response in the worst case.
      schema:
        type: integer
        minimum: 1
        maximum: 3000
        default: 600
      example: 200
    FrameMs:
      name: frame_ms
      in: query
      required: false
      description: Accept image/gif only. Milliseconds per frame (stored in 10 ms units). Default 100.
      schema:
        type: integer
        minimum: 20
        maximum: 5000
        default: 100
      example: 50
    Trail:
      name: trail
      in: query
      required: false
      description: Accept image/gif only. Steps of trail behind each UAV. Default 8.
      schema:
        type: integer
        minimum: 0
        maximum: 100
        default: 8
      example: 8
    Focus:
      name: focus
      in: query
      required: false
      description: Fleet view only. The id of a UAV of the scenario; it and its neighbours are drawn in colour, the rest faded.
      schema:
        type: string
        minLength: 1
        maxLength: 256
      example: u17
    Window:
      name: window
      in: query
      required: false
      description: Fleet view only. `T0,T1` in seconds, 0 <= T0 < T1; only the paths and conflicts between them are drawn.
      schema:
        type: string
        pattern: '^[^,]+,[^,]+$'
      example: '10,40'
  headers:
    SessionRetryAfter:
      description: Seconds before a retry is worth it, >= 1.
      schema:
        type: integer
        minimum: 1
    RetryAfter:
      description: Seconds until the queue is likely to have room (or a new worker is up, or held results are written), 1 to 120.
      schema:
        type: integer
        minimum: 1
        maximum: 120
    Allow:
      description: The methods this path accepts.
      schema:
        type: string
        examples: [POST, 'GET, HEAD']
  responses:
    MalformedJson:
      description: |
        The body is not JSON; `errors[0].path` is where the parser stopped. Or its length is
        ambiguous (`errors[0].path` is `Content-Length`): Content-Length copies that disagree, one
        that is not a decimal number, or Content-Length with Transfer-Encoding; the connection then
        closes.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            conflictingLengths:
              value:
                type: urn:ecaso:problem:malformed-request
                title: Malformed request
                status: 400
                detail: the request could not be parsed as HTTP
                errors:
                  - path: Content-Length
                    message: the request has conflicting Content-Length values (41 and 2)
            truncated:
              value:
                type: urn:ecaso:problem:malformed-request
                title: Malformed request
                status: 400
                detail: the body is not valid JSON
                errors:
                  - path: uavs[0]
                    message: "malformed JSON: parse error at line 1, column 31: syntax error while parsing object - unexpected end of input; expected '}'"
    InvalidScenario:
      description: |
        Valid JSON that is not a valid scenario, or bad query parameters. Every problem is
        listed, not only the first. Numbers too large for a double (e.g. 1e999) also land here,
        as does JSON nested deeper than 64 levels of arrays and objects (named by the field that
        holds it), and a scenario whose worst-case result would exceed the server's `--max-response`
        (errors name max_steps, uavs and the output options that are on, and say which change would
        make it fit: an output option off, a lower max_steps, fewer UAVs). Messages quote at most
        about 60 characters of any value.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            twoProblems:
              value:
                type: urn:ecaso:problem:invalid-input
                title: Invalid input
                status: 422
                detail: the scenario is invalid; every problem is listed in errors
                errors:
                  - path: epsilon
                    message: epsilon must be in (0, 1) (got 1)
                  - path: uavs[3].sigma
                    message: uavs[3].sigma must be > 0 (got -1)
            mixedDimensions:
              value:
                type: urn:ecaso:problem:invalid-input
                title: Invalid input
                status: 422
                detail: the scenario is invalid; every problem is listed in errors
                errors:
                  - path: uavs[3].target
                    message: uavs[3].target has 2 coordinates; this scenario is 3D (uavs[0].start has 3)
            overBudgetCap:
              value:
                type: urn:ecaso:problem:invalid-input
                title: Invalid input
                status: 422
                detail: the scenario asks for solver budgets beyond this service's caps
                errors:
                  - path: planner.node_limit
                    message: planner.node_limit must be at most 1000 on this service (ecaso serve --max-node-limit) (got 100000)
    InvalidSafetyRequest:
      description: >-
        Valid JSON with a missing, unknown or out-of-range field, a number beyond double range, or
        nesting deeper than 64 levels; every problem is listed.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            epsilonOne:
              value:
                type: urn:ecaso:problem:invalid-input
                title: Invalid input
                status: 422
                detail: the safety-distance request is invalid
                errors:
                  - path: epsilon
                    message: epsilon must be in (0, 1) (got 1)
    PayloadTooLarge:
      description: |
        The body is over the server's limit (`--max-body`, default 1 MiB = 1048576 bytes), with
        a Content-Length (answered before the body is read) or chunked (read only up to the
        limit). The service then reads and discards the rest of the body (at most 64 MiB, until
        the client is quiet for 1 s), so the client can read this answer, and closes the
        connection.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            tooBig:
              value:
                type: urn:ecaso:problem:payload-too-large
                title: Payload too large
                status: 413
                detail: the request body is larger than the service accepts (--max-body 1048576 bytes)
                errors:
                  - path: ''
                    message: the body is 2097152 bytes; the limit is 1048576
    RequestTimeout:
      description: |
        The request's headers and body did not arrive within `--request-timeout` (default 10 s)
        of its first byte. The connection closes.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            slowBody:
              value:
                type: urn:ecaso:problem:request-timeout
                title: Request timeout
                status: 408
                detail: the request did not arrive in time (--request-timeout)
                errors:
                  - path: ''
                    message: the headers and body must arrive within 10 s of the request's first byte
    UriTooLong:
      description: The request line (method, path and query) is longer than 8192 bytes.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            longQuery:
              value:
                type: urn:ecaso:problem:uri-too-long
                title: URI too long
                status: 414
                detail: the request URI is too long
                errors:
                  - path: path
                    message: the request line (method, path and query) may take at most 8192 bytes
    UnsupportedMediaType:
      description: The body is not declared as JSON (`Content-Type` must be `application/json`).
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            textPlain:
              value:
                type: urn:ecaso:problem:unsupported-media-type
                title: Unsupported media type
                status: 415
                detail: the scenario must be sent as application/json
                errors:
                  - path: Content-Type
                    message: Content-Type must be application/json (got "text/plain")
    NotAcceptable:
      description: >-
        The `Accept` header allows none of `application/json`, `image/png`, `image/gif`, `text/html` and
        `application/geo+json`, or asks for `application/geo+json` for a scenario without `frame`.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            html:
              value:
                type: urn:ecaso:problem:not-acceptable
                title: Not acceptable
                status: 406
                detail: the mission result is available as application/json, image/png or application/geo+json
                errors:
                  - path: Accept
                    message: Accept must allow application/json, image/png or application/geo+json (got "text/html")
    NotFound:
      description: No resource at this path.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            typo:
              value:
                type: urn:ecaso:problem:not-found
                title: Not found
                status: 404
                detail: no resource at /v1/mission; see GET /v1/openapi.yaml
                errors:
                  - path: path
                    message: no resource at /v1/mission
    MethodNotAllowed:
      description: Another method on this path (PUT, PATCH, DELETE, OPTIONS, or GET on a POST path); `Allow` lists the right ones.
      headers:
        Allow:
          $ref: '#/components/headers/Allow'
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            getMissions:
              value:
                type: urn:ecaso:problem:method-not-allowed
                title: Method not allowed
                status: 405
                detail: 'GET is not allowed on /v1/missions; allowed: POST'
                errors:
                  - path: method
                    message: 'method GET is not one of: POST'
    QueueFull:
      description: |
        The service cannot fly the mission now; `type` says why. Retry after `Retry-After` seconds
        (absent on shutting-down: retry elsewhere).
        - `urn:ecaso:problem:queue-full`: `--queue` missions (default 16) are already flying or waiting.
        - `urn:ecaso:problem:worker-lost`: the worker process flying it died; a new one is starting.
        - `urn:ecaso:problem:memory-limit`: its worker grew past `--max-worker-memory` (default 2048 MiB) and was stopped; no `Retry-After`, as the same mission would again.
        - `urn:ecaso:problem:shutting-down`: the service got SIGTERM and the mission could not finish within the drain.
        - `urn:ecaso:problem:results-unread`: the results held for clients still reading them reached `--max-held-responses` (default 256 MiB); `Retry-After` is `--write-timeout`, within which a held result is freed.
        - `urn:ecaso:problem:too-many-connections`: `--max-connections` are open (answered before the request is read).
      headers:
        Retry-After:
          $ref: '#/components/headers/RetryAfter'
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            busy:
              value:
                type: urn:ecaso:problem:queue-full
                title: Service busy
                status: 503
                detail: the mission queue is full (16 missions admitted); retry after 4 s
                errors: []
            workerLost:
              value:
                type: urn:ecaso:problem:worker-lost
                title: Mission worker lost
                status: 503
                detail: the mission worker ended unexpectedly; a new one is starting, retry
                errors: []
            shuttingDown:
              value:
                type: urn:ecaso:problem:shutting-down
                title: Service shutting down
                status: 503
                detail: the service is shutting down and the mission did not reach a step boundary within the drain
                errors: []
            resultsUnread:
              value:
                type: urn:ecaso:problem:results-unread
                title: Too many results still being read
                status: 503
                detail: the service holds 301.2 MiB of mission results its clients have not read yet (--max-held-responses 256 MiB); retry after 10 s
                errors: []
    MissionDeadline:
      description: |
        The mission was still inside one planning step `--kill-grace` (default 2 s) after its
        wall-time budget (`--timeout`, default 30 s) ran out, so its worker was stopped. Missions
        that reach a step boundary in time are answered 200 with `status: timeout` instead.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            stuckInAStep:
              value:
                type: urn:ecaso:problem:mission-deadline
                title: Mission deadline exceeded
                status: 504
                detail: the mission was still inside a planning step 2 s after its 30 s deadline (ecaso serve --timeout) and was stopped; ask for smaller budgets or fewer UAVs
                errors: []
    InternalError:
      description: An unexpected failure (500). The body never carries internals; the reason goes to the server's log.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            internal:
              value:
                type: urn:ecaso:problem:internal-error
                title: Internal error
                status: 500
                detail: the service failed to handle this request; the failure is logged
                errors: []
    InvalidSessionRequest:
      description: A session, step or patch document with bad fields; every problem is listed and nothing was applied.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            badFixes:
              value:
                type: urn:ecaso:problem:invalid-input
                title: Invalid input
                status: 422
                detail: the step is invalid; every problem is listed in errors
                errors:
                  - path: fixes[1].id
                    message: fixes[1].id names no UAV of this session (got "Z")
                  - path: fixes[2].id
                    message: 'fixes[2].id repeats fixes[0] ("A"): one fix per UAV and step'
    SessionNotFound:
      description: No such session. It was deleted, expired after the idle TTL, its worker was lost, or the service restarted without a session store (`--session-store none`).
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            expired:
              value:
                type: urn:ecaso:problem:not-found
                title: Not found
                status: 404
                detail: 'no session "6f1c0e2a9b7d4c3e8a5f0d1b2c3e4f5a": it was deleted, it expired after 300 s without a request, or its worker was lost; create a new one with POST /v1/sessions'
                errors:
                  - path: id
                    message: session "6f1c0e2a9b7d4c3e8a5f0d1b2c3e4f5a" does not exist
    StepConflict:
      description: |
        The step was not applied; `type` says why.
        - `urn:ecaso:problem:step-already-answered`: the last step, resent with a body other than the one it was answered for. Resend that body for the same answer, or send the next step.
        - `urn:ecaso:problem:conflict`: the step number is neither the next one nor the last one.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            skipped:
              value:
                type: urn:ecaso:problem:conflict
                title: Conflict
                status: 409
                detail: 'the step is out of order: the session expects step 1'
                errors:
                  - path: step
                    message: step must be the next step, 1 (got 2)
            resentWithAnotherBody:
              value:
                type: urn:ecaso:problem:step-already-answered
                title: Step already answered
                status: 409
                detail: 'step 9 was already answered, and this body differs from the one it answered: resend that body to get the same answer again, or send step 10 next'
                errors:
                  - path: step
                    message: step was already answered for a different body; only an identical resend is answered again, and the next step is 10
    TooManySessions:
      description: The server has `--max-sessions` sessions open. `Retry-After` is the seconds until the least recently used one expires.
      headers:
        Retry-After:
          $ref: '#/components/headers/SessionRetryAfter'
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            full:
              value:
                type: urn:ecaso:problem:too-many-sessions
                title: Too many sessions
                status: 429
                detail: the service has 64 sessions open (--max-sessions); delete one or retry after 212 s
                errors:
                  - path: ''
                    message: at most 64 sessions may be open at once
    StepsBusy:
      description: |
        The step was not applied; `type` says why.
        - `urn:ecaso:problem:queue-full`: too many session steps are being planned at once. Retry after `Retry-After` seconds.
        - `urn:ecaso:problem:memory-limit`: the session's worker grew past `--max-worker-memory` and was stopped; the session ended.
        - `urn:ecaso:problem:worker-lost`: the session's worker ended unexpectedly; the session ended.
        - `urn:ecaso:problem:session-store`: the session store could not commit the step. Resend it after `Retry-After` seconds; the session carries on from its last committed step.
      headers:
        Retry-After:
          $ref: '#/components/headers/SessionRetryAfter'
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            busy:
              value:
                type: urn:ecaso:problem:queue-full
                title: Service busy
                status: 503
                detail: 6 session steps are being planned already; retry this step (it was not applied) after 1 s
                errors: []
    SessionWorkerUnavailable:
      description: |
        The call was not applied; `type` says why (all but `session-store` end the session with its worker).
        - `urn:ecaso:problem:memory-limit`: the worker grew past `--max-worker-memory` (default 2048 MiB).
        - `urn:ecaso:problem:worker-lost`: the worker ended unexpectedly, none could be started (then `Retry-After`), or a stored session could not be rebuilt.
        - `urn:ecaso:problem:session-store`: the session store could not commit the call (then `Retry-After`); for a create or a patch, nothing was applied, and the session carries on from its last committed call.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            memory:
              value:
                type: urn:ecaso:problem:memory-limit
                title: Worker memory limit
                status: 503
                detail: the session's step call needed more than 2048 MiB (ecaso serve --max-worker-memory) and was stopped; it was not applied, and the session ended with its worker. Create a new session with fewer UAVs in conflict or the qp method
                errors: []
    SessionCallDeadline:
      description: |
        The call was still running its `planner.step_time_limit` plus `--kill-grace` after it
        began, so the session's worker was stopped. The call was not applied and the session
        ended with its worker.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          examples:
            stuckInAStep:
              value:
                type: urn:ecaso:problem:session-deadline
                title: Session call deadline exceeded
                status: 504
                detail: the session's step call was still running 7 s after it began (its step_time_limit plus ecaso serve --kill-grace) and was stopped; it was not applied, and the session ended with its worker. Create a new session with a smaller step_time_limit, fewer UAVs or the qp method
                errors: []
  schemas:
    Point:
      type: array
      description: >-
        A scenario position [x, y], m, each coordinate within +-1e7; in a scenario with `frame`,
        [lon, lat] in degrees (lon in [-180, 180], lat in [-90, 90]) at most 100 km from
        frame.origin, else 422 naming the field.
      prefixItems:
        - type: number
          minimum: -10000000
          maximum: 10000000
        - type: number
          minimum: -10000000
          maximum: 10000000
      minItems: 2
      maxItems: 2
      items: false
      examples:
        - [0, 100]
    NullablePoint:
      description: >-
        A position [x, y], m, or [lon, lat], degrees, when the scenario gave `frame`; in a 3D
        scenario a third number, the altitude (m), follows (a velocity's third is its climb rate,
        m/s). A coordinate is null only if it was not finite.
      type: array
      minItems: 2
      maxItems: 3
      items:
        type: [number, 'null']
    UavPosition:
      type: array
      description: >-
        A UAV's start, target or waypoint: [x, y] m, or [x, y, z] in a 3D scenario (z the altitude,
        m, inside `altitude`). The same count throughout one scenario: the first position read (or
        `dimensions`) sets it, and a position with the other count is a 422 naming it ("uavs[3].target
        has 2 coordinates; this scenario is 3D (uavs[0].start has 3)"). Each coordinate within
        +-1e7. In a scenario with `frame`, [lon, lat] in degrees (lon in [-180, 180], lat in
        [-90, 90]) at most 100 km from frame.origin, and in 3D [lon, lat, altitude], the altitude
        in m passed through as given.
      minItems: 2
      maxItems: 3
      items:
        type: number
        minimum: -10000000
        maximum: 10000000
      examples:
        - [0, 100]
        - [0, 100, 30]
    AltitudeBand:
      type: object
      description: >-
        3D scenarios only, and required there: the floor and ceiling of the airspace, m, each within
        +-1e7, min < max. Every start, target and waypoint altitude must lie inside it.
      additionalProperties: false
      required: [min, max]
      properties:
        min:
          type: number
          minimum: -10000000
          maximum: 10000000
        max:
          type: number
          minimum: -10000000
          maximum: 10000000
      examples:
        - {min: 10, max: 120}
    SeparationMinima:
      type: object
      description: >-
        3D scenarios only (a 422 naming `separation` in 2D): the cylinder separation volume, the
        aviation form. A pair is in conflict only when its centres are closer than `horizontal` in
        the plane and than `vertical` in altitude at one instant; the chance constraint, the planner's
        rows, `collisions` and the risk ledger all use the cylinder, and the bodies' radii are then not
        part of the conflict. Absent: the sphere of radius r_a + r_b. docs/method.md, "Cylinder
        separation". Not to be confused with planner.separation, the 2D polygon form.
      additionalProperties: false
      required: [horizontal, vertical]
      properties:
        horizontal:
          type: number
          description: Horizontal minimum H, m, in (0, 1e6].
          exclusiveMinimum: 0
          maximum: 1000000
        vertical:
          type: number
          description: Vertical minimum V, m, in (0, 1e6].
          exclusiveMinimum: 0
          maximum: 1000000
      examples:
        - {horizontal: 5, vertical: 3}
    Scenario:
      type: object
      description: A mission to fly. Every key but `uavs` has a default. Units are m, s and m/s.
      additionalProperties: false
      required: [uavs]
      properties:
        name:
          type: string
          description: Label echoed in the result. Default "scenario".
          default: scenario
          examples: [paper-8uav]
        epsilon:
          type: number
          description: Allowed collision probability per pair and step, in [1e-12, 1) (the range the chance math is tested over). Default 0.01. Exclusive with `risk.mission`.
          minimum: 1.0e-12
          exclusiveMaximum: 1
          default: 0.01
        risk:
          $ref: '#/components/schemas/MissionRisk'
        tau:
          type: number
          description: Time step, s, in [0.001, 3600]. Default 1.
          minimum: 0.001
          maximum: 3600
          default: 1.0
        seed:
          type: integer
          description: Seed of the mission's one RNG (GPS noise), 0 to 2^64 - 1. Same scenario and seed, same result. Default 1.
          minimum: 0
          maximum: 18446744073709551615
          default: 1
        max_steps:
          type: integer
          description: >-
            Steps before the mission ends with status `max_steps`, 1 to the server's `--max-steps` (default 20000).
            Default 2000. Every UAV must be able to reach its target within it flying straight at v_max
            (|target - start| - arrival_tolerance <= max_steps tau v_max), and the worst-case result
            (every UAV flying all max_steps, with the output options asked for) must fit the server's
            `--max-response` (default 256 MiB); otherwise 422 naming max_steps, uavs and the output options,
            and the change that would make it fit.
          minimum: 1
          maximum: 20000
          default: 2000
        arrival_tolerance:
          type: number
          description: A UAV whose planned next position is within this of its target, by its estimate, arrives, m, in [0, 1e6]. Start and target must differ by more. Default 0.1.
          minimum: 0
          maximum: 1000000
          default: 0.1
        stall_steps:
          type: integer
          description: Steps in which no UAV arrived and none got closer to its target (by its estimate) than its last mark by more than max(0.5 m, 3 sigma of the estimate), before the mission ends with status `deadlock`, 1 to 1000000. Default 20.
          minimum: 1
          maximum: 1000000
          default: 20
        arrival_priority:
          type: boolean
          description: When two targets lie closer than the pair's required separation plus 1 m, the lower-indexed UAV lands first and the other holds at that distance from its target until it has; false lets both hover short of their targets (a jam the stall detector ends). Default true.
          default: true
        frame:
          $ref: '#/components/schemas/GeoFrame'
        dimensions:
          type: integer
          description: >-
            2 (the plane) or 3 (each UAV also has an altitude: docs/method.md, "Three dimensions").
            Optional: the count of the first UAV position sets it. A 3D scenario needs `altitude`, and
            flies under planner.method "qp" (the default) and "none"; any other method, planner.uncertainty
            "filter", chance_formula "paper-q2", separation "paper-l1", miqp_solver "bonmin",
            filter.fix_monitor, planner.rules.opposed_flows, non-cooperative UAVs,
            lost_link, and under qp waypoints and planner.rules.no_closing_rows false are a 422
            naming the field ("is not available in 3D yet"). In 3D obstacles and zones are prisms
            between their lower and upper limits (docs/method.md, "Prisms in 3D"). A live session
            may be 3D too.
          minimum: 2
          maximum: 3
        altitude:
          $ref: '#/components/schemas/AltitudeBand'
        separation:
          $ref: '#/components/schemas/SeparationMinima'
        obstacle_epsilon:
          $ref: '#/components/schemas/ObstacleEpsilon'
        obstacles:
          type: array
          description: >-
            Buildings and no-fly zones no UAV body may enter, in the scenario's frame, with unique
            names (over obstacles and zones). At most the server's obstacle cap, and 10000 vertices
            per ring. Default none.
          items:
            $ref: '#/components/schemas/Obstacle'
        zones:
          $ref: '#/components/schemas/Zones'
        area:
          description: Optional operating area, m (with `frame`, the [lon, lat] box between its south-west and north-east corners); when given, every start and target must lie inside it and max must exceed min on both axes. Default none.
          oneOf:
            - $ref: '#/components/schemas/Area'
            - type: 'null'
        planner:
          $ref: '#/components/schemas/PlannerSettings'
        filter:
          type: object
          description: Kalman filter settings.
          additionalProperties: false
          properties:
            process_noise:
              type: number
              description: Process noise q, Q = q G G^T, (m/s^2)^2, in [0, 1e6]. Default 0, as in the paper.
              minimum: 0
              maximum: 1000000
              default: 0
            intruder_process_noise:
              type: number
              description: The process noise q of a non-cooperative UAV's constant-velocity track, (m/s^2)^2, in [0, 1e6]. Default 1.
              minimum: 0
              maximum: 1000000
              default: 1
            fix_monitor:
              type: boolean
              description: >-
                Test each fix against the filter's prediction (docs/method.md, "Fix monitor": the sum of
                the last 5 normalised innovations squared against the chi-square(10) quantile at a
                false-alarm rate of 1e-3 per test). A UAV that fails is flagged and treated as
                non-cooperative until it passes again. Default false.
              default: false
            preflight_fixes:
              type: integer
              description: >-
                Fixes each UAV takes at rest on its pad before t = 0, in [1, 3600]: the world hands the
                filter their mean as the first fix, and the filter starts from P0 = sigma^2 / n
                (docs/method.md, "Pre-flight fixes"). Default 1, the paper's single first fix.
              minimum: 1
              maximum: 3600
              default: 1
        output:
          type: object
          description: What the result carries besides the metrics.
          additionalProperties: false
          properties:
            trajectories:
              type: boolean
              description: Include per-UAV trajectories. Default true.
              default: true
            diagnostics:
              type: boolean
              description: Include per pair-step constraint diagnostics. Default false.
              default: false
            rules:
              type: boolean
              description: >-
                Include `step_rules` (per step, the controller's rules that fired and the qp stage
                that answered) and each diagnostic's `requirement`. Default false.
              default: false
        uavs:
          type: array
          description: The fleet, 1 to the server's `--max-uavs` (default 256) UAVs with unique ids and non-overlapping starts.
          minItems: 1
          maxItems: 256
          items:
            $ref: '#/components/schemas/Uav'
    GeoFrame:
      type: object
      description: >-
        Optional. With it every position of the scenario (uavs[].start, uavs[].target, area) is
        [lon, lat] in degrees (WGS84, GeoJSON order), at most 100 km from the origin; the mission
        flies in the plane tangent to the ellipsoid at the origin (east, north, m), and the result
        gives positions in [lon, lat] again. A live session takes it too: every position in and
        out of it (targets, waypoints, fixes, estimates, obstacles) is then [lon, lat], through the
        same conversion; velocities stay m/s east-north and covariances m^2.
      additionalProperties: false
      required: [origin]
      properties:
        origin:
          type: array
          description: '[lon, lat] in degrees, lon in [-180, 180], lat in [-90, 90].'
          prefixItems:
            - type: number
              minimum: -180
              maximum: 180
            - type: number
              minimum: -90
              maximum: 90
          minItems: 2
          maxItems: 2
          items: false
          examples:
            - [8.5417, 47.3769]
    MissionGeoJson:
      type: object
      description: >-
        An RFC 7946 FeatureCollection in [lon, lat]: one LineString per UAV (its true path, its
        outcome as properties, kind "trajectory"), one Polygon per obstacle or zone (kind
        "obstacle", its name; a circle as a 64-gon), one Point per collision (kind "collision") and
        one per incursion (kind "incursion": uav, obstacle, t, clearance),
        with the mission's name, status, steps, mission_time, epsilon, frame and metrics as
        foreign members.
      required: [type, features, name, status, steps, mission_time, epsilon, frame, metrics]
      properties:
        type:
          const: FeatureCollection
        name:
          type: string
        status:
          type: string
          enum: [completed, max_steps, deadlock, timeout]
        steps:
          type: integer
          minimum: 0
        mission_time:
          type: number
          minimum: 0
        epsilon:
          type: number
        frame:
          $ref: '#/components/schemas/GeoFrame'
        metrics:
          $ref: '#/components/schemas/Metrics'
        features:
          type: array
          items:
            type: object
            required: [type, geometry, properties]
            properties:
              type:
                const: Feature
              geometry:
                type: object
                required: [type, coordinates]
                properties:
                  type:
                    enum: [LineString, Point, Polygon]
                  coordinates:
                    type: array
              properties:
                type: object
                required: [kind]
                properties:
                  kind:
                    enum: [trajectory, collision, obstacle, incursion]
                  shape:
                    description: kind obstacle only.
                    enum: [polygon, circle]
    Area:
      type: object
      description: Axis-aligned bounds, m.
      additionalProperties: false
      required: [min, max]
      properties:
        min:
          $ref: '#/components/schemas/Point'
        max:
          $ref: '#/components/schemas/Point'
    PlannerSettings:
      type: object
      description: How each step is planned.
      additionalProperties: false
      properties:
        method:
          type: string
          description: |
            `qp` (default, chosen by measurement): this project's planner. The least change of
            velocity under the chance constraint, every pair's half-plane held over the whole step
            and `look_ahead` seconds ahead, as an exact QP on inscribed polygons (dual active-set
            solver) with sequential re-linearisation; the fast, short-detour one, to K = 1000 and
            beyond. `miqp`: the paper's mixed-binary program, solved to proven optimality (see
            `miqp_solver`). `nlp`: exact
            non-convex separation, Ipopt. `linearized`: convex half-planes, Ipopt. `fixed-margin`:
            deterministic baseline keeping d_th + margin. `none`: straight lines, no avoidance.
          enum: [miqp, nlp, linearized, qp, fixed-margin, none]
          default: qp
        separation:
          type: string
          description: miqp only. `polygon` (default, safe) or `paper-l1`, the paper's L1 form kept for reproduction.
          enum: [polygon, paper-l1]
          default: polygon
        miqp_solver:
          type: string
          description: >-
            miqp only. `branch-and-bound` (default): the engine's own disjunctive branch-and-bound,
            which branches on each pair's faces and bounds every node exactly (outer approximation of
            the speed and progress discs, dual active-set QP). `bonmin`: Bonmin B-BB, the paper's
            solver. Both solve the same program; results echo it for miqp only.
          enum: [branch-and-bound, bonmin]
          default: branch-and-bound
        faces:
          type: integer
          description: Faces of the separation polygon, 3 to 64. Default 8.
          minimum: 3
          maximum: 64
          default: 8
        uncertainty:
          type: string
          description: Where the chance constraint's sigma comes from. `gps` (default, the paper) or `filter` (the filter's predicted variance).
          enum: [gps, filter]
          default: gps
        chance_formula:
          type: string
          description: '`marcum-q1` (default, correct) or `paper-q2`, the paper''s printed formula, which under-estimates the risk.'
          enum: [marcum-q1, paper-q2]
          default: marcum-q1
        margin:
          type: number
          description: fixed-margin only, m, in [0, 1e6]. Default 1.
          minimum: 0
          maximum: 1000000
          default: 1.0
        step_time_limit:
          type: [number, 'null']
          description: >-
            Wall-clock guard per step, s, > 0: it bounds the whole step (every conflict cluster, every
            solver run and the fallback); clusters left when it passes hover. Default (absent or null)
            10 tau, a safety net that the deterministic budgets keep from firing. Set it (e.g. tau / 2) for real-time use: a step it
            stops depends on the machine's speed, so results then stop being reproducible; each such
            step is counted in metrics.solver.wall_clock_hits. The HTTP service caps it, explicit
            or by default, at `--max-step-time` (default 30 s).
          exclusiveMinimum: 0
        max_iterations:
          type: integer
          description: Ipopt iterations per solve, 1 to 100000. Default 300. The HTTP service caps it at `--max-ipopt-iterations` (default 3000).
          minimum: 1
          maximum: 100000
          default: 300
        node_limit:
          type: integer
          description: miqp only, branch-and-bound nodes per conflict cluster of a step, 1 to 10000000. Default 1000 (the branch-and-bound's relaxations take about 0.1 ms each; Bonmin's `tree_iteration_limit` of 150 Ipopt iterations stops it long before). A node is one relaxation solved; for `branch-and-bound` it is one node's convex QCQP (its cut rounds included), for `bonmin` one node's Ipopt NLP. The HTTP service caps it at `--max-node-limit` (default 1000).
          minimum: 1
          maximum: 10000000
          default: 1000
        tree_iteration_limit:
          type: integer
          description: miqp with `miqp_solver` bonmin only, Ipopt iterations per conflict cluster of a step, summed over Bonmin's tree, 1 to 100000000. Default 150. A deterministic budget that tracks the cluster's work. The HTTP service caps it at `--max-tree-iterations` (default 10000).
          minimum: 1
          maximum: 100000000
          default: 150
        roundabout_deg:
          type: number
          description: Anticlockwise turn of the separation normal for closing pairs, degrees, in [0, 90); breaks symmetric head-on stalls. Default 20.
          minimum: 0
          exclusiveMaximum: 90
          default: 20
        look_ahead:
          type: number
          description: qp only, s, in [0, 30]. Each pair's half-plane must hold this long ahead under the planned velocities, so pairs that would meet within it turn early and by little (ORCA's time horizon); values up to tau mean the step alone. Default 3.
          minimum: 0
          maximum: 30
          default: 3
        swap_plan:
          type: boolean
          description: >-
            qp only. At the start of a mission that is a symmetric swap of at least 16 UAVs too
            crowded for one roundabout ring (circle-K), search a whole-mission plan that keeps
            lambda at every instant within 1.10 of the time bound (whole steps), and steer each
            UAV along it; the chance constraint is unchanged, so the plan sets only where each UAV
            would like to be. It lands such swaps on time and costs distance; false turns out of
            the crowd step by step instead. Default true.
          default: true
        rules:
          $ref: '#/components/schemas/RuleSwitches'
        direction_correction:
          type: string
          description: >-
            Under `uncertainty: filter` only: how the required distance allows for the separation
            direction being taken from the same noisy estimate. `direction-free` (default) requires
            D_th + s sqrt(2 ln(1/epsilon)), safe whatever the direction; `lean` adds only the lean's
            first-order mean s^2 / |estimated offset| (less detour, not a guarantee: measured 1.1 to 1.4
            times epsilon with pairs pressed together); `none` keeps lambda, as the paper does.
            Ignored under `gps`.
          enum: [direction-free, lean, none]
          default: direction-free
    Uav:
      type: object
      additionalProperties: false
      required: [id, start]
      # A non-cooperative UAV takes no commands and needs no target.
      if:
        required: [cooperative]
        properties:
          cooperative:
            const: false
      else:
        required: [target]
        properties:
          target: true
      properties:
        id:
          type: string
          description: Unique, non-empty.
          minLength: 1
          examples: [U1]
        start:
          $ref: '#/components/schemas/UavPosition'
        target:
          $ref: '#/components/schemas/UavPosition'
        radius:
          type: number
          description: Body radius r, m, in (0, 1e6]. Default 0.5.
          exclusiveMinimum: 0
          maximum: 1000000
          default: 0.5
        sigma:
          type: number
          description: >-
            GPS standard deviation per axis, m, in [1e-9, 1e6]. Default 1. A tiny sigma is valid: lambda
            then tends to D_th (the chance math's flat-edge limit, D_th + s z_(1-epsilon)).
          minimum: 1.0e-9
          maximum: 1000000
          default: 1.0
        v_max:
          type: number
          description: Speed limit, m/s, in (0, 1000]. Default 5.
          exclusiveMinimum: 0
          maximum: 1000
          default: 5.0
        sigma_vertical:
          type: number
          description: >-
            3D scenarios only: GPS standard deviation of altitude, m, in [1e-9, 1e6]. Default 1.5
            sigma (GPS is typically 1.5 to 2 times worse vertically).
          minimum: 1.0e-9
          maximum: 1000000
        v_max_vertical:
          type: number
          description: 3D scenarios only (a 422 in 2D), the climb and descent rate limit, m/s, in (0, 1000]. Default 2.
          exclusiveMinimum: 0
          maximum: 1000
          default: 2.0
        waypoints:
          $ref: '#/components/schemas/Waypoints'
        on_arrival:
          $ref: '#/components/schemas/OnArrival'
        cooperative:
          type: boolean
          description: >-
            False for traffic that takes no commands (another operator's drone, a lost link): the
            controller tracks it with a constant-velocity filter and the cooperative UAVs keep clear
            of it (docs/method.md, "Non-cooperative traffic"). It needs no target: a session takes
            none; in a mission the world flies it along its waypoints, then to its target if given,
            straight at v_max, and it leaves at the last (a mission needs waypoints or a target);
            its arrival is not part of completion. Default true.
          default: true
        wind:
          description: >-
            Missions only (a session refuses it): a drift the simulated world adds to the UAV's
            motion, m/s, speed at most 1000, so that it does not fly its commands (a fault for the
            fix monitor). Default [0, 0]. In a 3D scenario a third number, the vertical drift, may follow.
          $ref: '#/components/schemas/UavPosition'
        lost_link:
          type: boolean
          description: >-
            Missions only (a session refuses it), for a cooperative UAV: its link is lost, so that
            the simulated world flies it as a non-cooperative UAV (its waypoints, then its target,
            straight at v_max; it hovers there until it arrives) whatever its commands, while the
            controller believes it cooperative (a fault for the fix monitor). Default false; a 3D
            scenario refuses true.
          default: false
    Waypoints:
      type: array
      description: Points the UAV must pass, in order, before its target; at most 1000. Default none.
      maxItems: 1000
      items:
        $ref: '#/components/schemas/Waypoint'
    Waypoint:
      type: object
      additionalProperties: false
      required: [position]
      properties:
        position:
          $ref: '#/components/schemas/UavPosition'
        tolerance:
          type: number
          description: Pass radius, m, in (0, 1e6]. Default 1.
          exclusiveMinimum: 0
          maximum: 1000000
          default: 1.0
    OnArrival:
      type: string
      description: At its target the UAV leaves the airspace (`leave`, the paper's) or stays there as a hovering body the others avoid (`hover`; its target may then equal its start). Default leave.
      enum: [leave, hover]
      default: leave
    MissionRisk:
      type: object
      additionalProperties: false
      description: >-
        A mission budget (docs/method.md, "Mission budget"): each step is planned at its own
        epsilon from the budget left, so that the risk ledger's total stays within `mission`.
        Exclusive with `epsilon` and `obstacle_epsilon`: 422 naming `risk.mission`.
      properties:
        mission:
          type: number
          description: Allowed probability of any contact (pairs, obstacles, tracks) over the whole mission, in [1e-12, 1).
          minimum: 1.0e-12
          exclusiveMaximum: 1
    ObstacleEpsilon:
      type: number
      description: Allowed probability that a UAV's body touches one obstacle within a step, in [1e-12, 1). Default epsilon.
      minimum: 1.0e-12
      exclusiveMaximum: 1
    Ring:
      type: array
      description: >-
        A simple ring of 3 to 10000 vertices (either orientation; a closing vertex equal to the
        first may be given, the 10001st item, and is dropped), each a Point in the scenario's frame.
      minItems: 3
      maxItems: 10001
      items:
        $ref: '#/components/schemas/Point'
    Obstacle:
      type: object
      description: A named polygon (holes allowed) or circle, grown by its buffer. Exactly one of polygon, circle. A start, target or waypoint inside it (buffer included) is a 422 naming the UAV and the obstacle.
      additionalProperties: false
      required: [name]
      properties:
        name:
          type: string
          description: Unique over obstacles and zones; carried into the results.
          minLength: 1
        polygon:
          $ref: '#/components/schemas/Ring'
        holes:
          type: array
          description: Free areas inside the polygon, each a simple ring inside it. Polygon only.
          items:
            $ref: '#/components/schemas/Ring'
        circle:
          type: object
          additionalProperties: false
          required: [center, radius]
          properties:
            center:
              $ref: '#/components/schemas/Point'
            radius:
              type: number
              description: m, in (0, 1e6].
              exclusiveMinimum: 0
              maximum: 1000000
        buffer:
          type: number
          description: Keep-out margin around it, m, in [0, 1e6]. Default 0.
          minimum: 0
          maximum: 1000000
          default: 0
        lower:
          type: number
          description: Lower vertical limit, m; unused in the plane. In 3D the prism's bottom (absent, from the ground).
        upper:
          type: number
          description: Upper vertical limit, m; unused in the plane. In 3D the prism's top, a building's height (absent, unbounded).
    Zones:
      description: >-
        Only with `frame` (else 422 naming `zones`): no-fly zones in [lon, lat], either an RFC 7946
        FeatureCollection or an EUROCAE ED-269 document. They become obstacles after the
        scenario's own `obstacles`, in document order, and errors name them by their path here
        (`zones.features[2].geometry.coordinates[0][1]`).
      oneOf:
        - $ref: '#/components/schemas/GeoJsonZones'
        - $ref: '#/components/schemas/Ed269Zones'
    GeoJsonZones:
      type: object
      description: >-
        Polygon and MultiPolygon features (a MultiPolygon gives one obstacle per polygon, named
        "<name>#<k>" from k = 1; the first ring is the outer one, the others holes; a position's
        third number, altitude, is ignored) and Point features with properties.radius. Other
        members are ignored.
      required: [type, features]
      properties:
        type:
          const: FeatureCollection
        features:
          type: array
          items:
            type: object
            required: [type, geometry]
            properties:
              type:
                const: Feature
              geometry:
                type: object
                required: [type, coordinates]
                properties:
                  type:
                    description: Any other type is a 422 naming geometry.type.
                    enum: [Polygon, MultiPolygon, Point]
                  coordinates:
                    type: array
              properties:
                type: [object, 'null']
                properties:
                  name:
                    type: string
                    description: Default "zone-<index>".
                  radius:
                    type: number
                    description: Point only, and required for it, m, in (0, 1e6].
                    exclusiveMinimum: 0
                    maximum: 1000000
                  buffer:
                    type: number
                    description: m, in [0, 1e6]. Default 0.
                    minimum: 0
                    maximum: 1000000
    Ed269Zones:
      type: object
      description: >-
        An ED-269 UAS geographical zone document. Each feature's geometries become obstacles named
        by its `name`, else its `identifier` (else "zone-<index>"; "<name>#<k>" when it has
        several); lower and upper limits are kept, in metres. Other members are ignored.
      required: [features]
      properties:
        features:
          type: array
          items:
            type: object
            required: [geometry]
            properties:
              identifier:
                type: string
              name:
                type: string
              geometry:
                type: array
                minItems: 1
                items:
                  type: object
                  required: [horizontalProjection]
                  properties:
                    uomDimensions:
                      description: Unit of the limits and of a circle's radius; default M. Any other is a 422.
                      enum: [M, FT]
                    lowerLimit:
                      type: number
                    upperLimit:
                      type: number
                    horizontalProjection:
                      type: object
                      required: [type]
                      properties:
                        type:
                          enum: [Polygon, Circle]
                        coordinates:
                          type: array
                          description: 'Polygon only: rings of [lon, lat], the first the outer one.'
                        center:
                          $ref: '#/components/schemas/Point'
                        radius:
                          type: number
                          description: Circle, in uomDimensions.
                          exclusiveMinimum: 0
    Incursion:
      type: object
      additionalProperties: false
      required: [t, uav, obstacle, position, clearance]
      properties:
        t:
          type: number
          description: Time of the least clearance, s.
        uav:
          type: string
        obstacle:
          type: string
        position:
          $ref: '#/components/schemas/NullablePoint'
        clearance:
          type: number
          description: Distance from the body to the keep-out region, m, negative inside.
    MissionResult:
      type: object
      description: The flown mission. Units m, s, m/s; solver times ms.
      additionalProperties: false
      required: [name, status, steps, mission_time, epsilon, tau, seed, planner, metrics, uavs, collisions, closest_approach]
      properties:
        name:
          type: string
        status:
          type: string
          description: How the mission ended.
          enum: [completed, max_steps, deadlock, timeout]
        steps:
          type: integer
          minimum: 0
        mission_time:
          type: number
          description: Simulated time flown, s.
          minimum: 0
        epsilon:
          type: [number, 'null']
          description: The scenario's epsilon; null with a mission budget (metrics.risk.budget).
        tau:
          type: number
          description: s
        seed:
          type: integer
          minimum: 0
        frame:
          description: The scenario's frame, present only when it gave one; positions are then [lon, lat].
          $ref: '#/components/schemas/GeoFrame'
        planner:
          $ref: '#/components/schemas/EffectivePlanner'
        metrics:
          $ref: '#/components/schemas/Metrics'
        uavs:
          type: array
          items:
            $ref: '#/components/schemas/UavOutcome'
        collisions:
          type: array
          description: Each pair-step whose continuous-time closest approach fell below r_a + r_b, on true positions; the first 1000 of them (metrics.collisions counts all).
          maxItems: 1000
          items:
            $ref: '#/components/schemas/Collision'
        incursion_events:
          type: array
          description: Present when the scenario has obstacles or waypoints. Each UAV-obstacle-step whose body entered the obstacle's keep-out region; the first 1000 (metrics.incursions counts all).
          maxItems: 1000
          items:
            $ref: '#/components/schemas/Incursion'
        closest_approach:
          description: The mission's least true centre distance; null with one UAV.
          oneOf:
            - $ref: '#/components/schemas/ClosestApproach'
            - type: 'null'
        trajectories:
          type: array
          description: Present when `output.trajectories` is true.
          items:
            $ref: '#/components/schemas/Trajectory'
        diagnostics:
          type: array
          description: Present when `output.diagnostics` is true.
          items:
            $ref: '#/components/schemas/PairDiagnostic'
        step_rules:
          type: array
          description: Present when `output.rules` is true. One entry per step with an active UAV.
          items:
            type: object
            additionalProperties: false
            required: [t, rules, stage]
            properties:
              t:
                type: number
                description: s
              rules:
                $ref: '#/components/schemas/RulesFired'
              stage:
                $ref: '#/components/schemas/QpStage'
        image_png_base64:
          type: string
          description: Present with `?include=image`. The PNG picture of the paths.
          contentEncoding: base64
          contentMediaType: image/png
    EffectivePlanner:
      type: object
      description: The planner settings the mission used, defaults filled in.
      additionalProperties: false
      required: [method, separation, faces, uncertainty, chance_formula, margin, step_time_limit, max_iterations, node_limit, tree_iteration_limit, roundabout_deg, look_ahead, direction_correction, paper_variants]
      properties:
        method:
          type: string
          enum: [miqp, nlp, linearized, qp, fixed-margin, none]
        separation:
          type: string
          enum: [polygon, paper-l1]
        miqp_solver:
          type: string
          description: Present for miqp only.
          enum: [branch-and-bound, bonmin]
        faces:
          type: integer
        uncertainty:
          type: string
          enum: [gps, filter]
        chance_formula:
          type: string
          enum: [marcum-q1, paper-q2]
        margin:
          type: number
          description: m
        step_time_limit:
          type: number
          description: s
        max_iterations:
          type: integer
        tree_iteration_limit:
          type: integer
        node_limit:
          type: integer
        roundabout_deg:
          type: number
          description: degrees
        look_ahead:
          type: number
          description: s
        swap_plan:
          type: boolean
          description: Present for qp only.
        rules:
          $ref: '#/components/schemas/RuleSwitches'
        direction_correction:
          type: string
          enum: [lean, direction-free, none]
        paper_variants:
          type: array
          description: A warning for each of the paper's printed (unsafe) forms in use.
          items:
            type: string
    Metrics:
      type: object
      additionalProperties: false
      required: [collisions, min_separation, min_clearance, extra_distance, straight_distance, chance_violations, safety_distance, risk, solver, estimation_rmse]
      properties:
        collisions:
          type: integer
          minimum: 0
        min_separation:
          type: [number, 'null']
          description: Least true centre distance in continuous time, m; null with one UAV.
        min_clearance:
          type: [number, 'null']
          description: Least of centre distance minus r_a + r_b, m; null with one UAV.
        extra_distance:
          type: number
          description: Sum over UAVs of path length minus straight distance, m.
        straight_distance:
          type: number
          description: Sum of start-to-target distances, m.
        flagged_steps:
          type: integer
          minimum: 1
          description: Present when the fix monitor flagged a UAV. UAV-steps flagged.
        intruder_collisions:
          type: integer
          minimum: 0
          description: Present when the scenario has non-cooperative UAVs. Contacts of a cooperative UAV's body with a non-cooperative one's, in continuous time, one per contact (not in collisions).
        min_intruder_separation:
          type: [number, 'null']
          description: Present with intruder_collisions. Least true centre distance between a cooperative and a non-cooperative UAV, m.
        incursions:
          type: integer
          minimum: 0
          description: Present when the scenario has obstacles or waypoints. UAV-obstacle-steps whose body entered an obstacle's keep-out region.
        min_obstacle_clearance:
          type: [number, 'null']
          description: Present with incursions. Least distance from a body to a keep-out region in continuous time, m, negative inside; null without obstacles.
        route_distance:
          type: [number, 'null']
          description: Present with incursions. Sum of the routes through the waypoints around the obstacles, m, the baseline of extra_distance.
        chance_violations:
          type: integer
          minimum: 0
          description: Pair-steps whose planned separation fell short of the requirement.
        safety_distance:
          type: [number, 'null']
          description: lambda, m, when the same for every pair; otherwise null.
        risk:
          $ref: '#/components/schemas/RiskLedger'
        paper_l1_worst_shortfall:
          type: number
          description: paper-l1 only, worst 1 - |mu| / lambda.
        solver:
          $ref: '#/components/schemas/SolverStats'
        estimation_rmse:
          type: object
          additionalProperties: false
          required: [gps, filter]
          properties:
            gps:
              type: number
              description: RMS of |fix - true|, m.
            filter:
              type: number
              description: RMS of |estimate - true|, m.
        estimation_rmse_vertical:
          type: object
          description: 3D scenarios only (estimation_rmse is then horizontal).
          additionalProperties: false
          required: [gps, filter]
          properties:
            gps:
              type: number
              description: RMS of the altitude fixes' errors, m.
            filter:
              type: number
              description: RMS of the altitude filter's errors, m.
    SolverStats:
      type: object
      additionalProperties: false
      required: [method, solves, failures, status_counts, budget_hits, wall_clock_hits, max_gap, nodes, iterations, total_ms, p50_ms, max_ms]
      properties:
        method:
          type: string
          enum: [miqp, nlp, linearized, qp, fixed-margin, none]
        solves:
          type: integer
          minimum: 0
        failures:
          type: integer
          minimum: 0
          description: Solves that failed or were infeasible and fell back.
        status_counts:
          type: object
          additionalProperties: false
          description: >-
            Solves by the step's status (the same names as a step's `status`); they sum to
            `solves`, and `fallback` + `failed` is `failures`.
          required: [optimal, budget_reached, fallback, failed]
          properties:
            optimal:
              type: integer
              minimum: 0
            budget_reached:
              type: integer
              minimum: 0
            fallback:
              type: integer
              minimum: 0
            failed:
              type: integer
              minimum: 0
        budget_hits:
          type: integer
          minimum: 0
        wall_clock_hits:
          type: integer
          minimum: 0
        max_gap:
          type: number
          description: Largest relative optimality gap accepted (miqp).
        nodes:
          type: integer
          minimum: 0
        iterations:
          type: integer
          minimum: 0
        total_ms:
          type: number
          description: Wall time in solves, ms; not reproducible.
        p50_ms:
          type: number
          description: ms; not reproducible.
        max_ms:
          type: number
          description: ms; not reproducible.
    RiskLedger:
      type: object
      additionalProperties: false
      required: [total, pairs, obstacles, intruders, beyond_range, worst_step, worst_step_t, over_epsilon, first_over_epsilon]
      description: >-
        The risk ledger (docs/method.md, "Risk ledger"): for every step, pair of cooperative UAVs, UAV and
        obstacle, and UAV and non-cooperative track, a bound on the probability, given the controller's
        estimates, of a contact within the step, summed over the mission. In a 3D scenario pairs are
        bounded in space (spheres, the altitude's error included); it has no obstacles or tracks.
      properties:
        total:
          type: number
          minimum: 0
          description: pairs + obstacles + intruders + beyond_range.
        pairs:
          type: number
          minimum: 0
        obstacles:
          type: number
          minimum: 0
        intruders:
          type: number
          minimum: 0
          description: Cooperative UAVs against non-cooperative and flagged UAVs' tracks.
        beyond_range:
          type: number
          minimum: 0
          description: The events farther apart than the ledger's range (12 sigmas), bounded together.
        worst_step:
          type: number
          minimum: 0
          description: The largest one step's total.
        worst_step_t:
          type: number
          description: When that step was planned, s.
        over_epsilon:
          type: integer
          minimum: 0
          description: Events whose bound exceeded their per-step epsilon (obstacle_epsilon for obstacles), where the per-step guarantee did not hold.
        first_over_epsilon:
          type: [number, 'null']
          description: The first step with such an event, s; null when none.
        budget:
          $ref: '#/components/schemas/RiskBudget'
    RiskBudget:
      type: object
      additionalProperties: false
      required: [mission, kept, remaining, overrun, least_step_epsilon, greatest_step_epsilon, replans, borrowed, not_kept, steps_not_kept]
      description: >-
        Present with `risk.mission` (docs/method.md, "Mission budget"). `kept` is true only when
        the mission's ledger, the sum of its steps' bounds, is at most `mission`.
      properties:
        mission:
          type: number
        kept:
          type: boolean
        remaining:
          type: number
          description: mission less what the steps were charged, each its ledger within its limit, else its share.
        overrun:
          type: number
          minimum: 0
          description: The ledgers of the steps not kept beyond their shares, summed; the probability of any contact is bounded by mission + overrun.
        least_step_epsilon:
          type: [number, 'null']
          description: The least per-event epsilon a step was planned at; null without a step.
        greatest_step_epsilon:
          type: number
        replans:
          type: integer
          minimum: 0
          description: Steps planned again at a smaller epsilon, summed.
        borrowed:
          type: integer
          minimum: 0
          description: Kept steps whose ledger exceeded their share, each within its limit, borrowing from the steps after it.
        not_kept:
          type: integer
          minimum: 0
          description: Steps whose ledger exceeded their limit.
        steps_not_kept:
          type: array
          maxItems: 20
          description: The first 20 of them.
          items:
            type: object
            additionalProperties: false
            required: [t, reason, spent, share, limit]
            properties:
              t:
                type: number
                description: When the step was planned, s.
              reason:
                $ref: '#/components/schemas/BudgetShortfall'
              spent:
                type: number
                description: The step's ledger.
              share:
                type: number
                description: Its share of the budget left, what its epsilon aimed at.
              limit:
                type: number
                description: The most it could have spent and been kept, the larger of its share and a quarter of the budget left.
    BudgetShortfall:
      type: string
      description: Why a step's ledger exceeded its limit (docs/method.md, "Mission budget").
      enum: [start_separation, deadline, fallback, young_filter, pairs, obstacles, intruders, exhausted]
    UavOutcome:
      type: object
      additionalProperties: false
      required: [id, arrived, arrival_time, path_length, straight_distance, extra_distance, final_error]
      properties:
        id:
          type: string
        arrived:
          type: boolean
        arrival_time:
          type: [number, 'null']
          description: s; null if it never arrived.
        path_length:
          type: number
          description: m
        straight_distance:
          type: number
          description: m
        extra_distance:
          type: number
          description: m
        final_error:
          type: number
          description: '|true final position - target|, m'
        risk:
          type: number
          minimum: 0
          description: Absent for a non-cooperative UAV. Its share of the risk ledger, the bounds of the events it was in (pairs, obstacles, tracks) summed over its steps.
        route_distance:
          type: [number, 'null']
          description: Present when the scenario has obstacles or waypoints. The route through its waypoints around the obstacles, m.
        waypoints_passed:
          type: integer
          minimum: 0
          description: Present with route_distance. Waypoints passed, in order.
        cooperative:
          type: boolean
          description: Present (false) for a non-cooperative UAV, which flew its own path; arrived says it reached its target and left. Not in the metrics' sums.
        flagged_steps:
          type: integer
          minimum: 1
          description: Present when the fix monitor flagged the UAV. Steps it was flagged.
        first_flagged:
          type: [number, 'null']
          description: Present with flagged_steps. Time of its first flag, s.
    Collision:
      type: object
      additionalProperties: false
      required: [t, a, b, position, distance]
      properties:
        t:
          type: number
          description: Time of closest approach, s.
        a:
          type: string
        b:
          type: string
        position:
          $ref: '#/components/schemas/NullablePoint'
        distance:
          type: number
          description: m
    ClosestApproach:
      type: object
      additionalProperties: false
      required: [t, a, b, position_a, position_b, distance]
      properties:
        t:
          type: number
          description: s
        a:
          type: string
        b:
          type: string
        position_a:
          $ref: '#/components/schemas/NullablePoint'
        position_b:
          $ref: '#/components/schemas/NullablePoint'
        distance:
          type: number
          description: m
    Trajectory:
      type: object
      description: '`t` and `true` have one entry more than `gps`, `estimate` and `velocity`.'
      additionalProperties: false
      required: [id, t, 'true', gps, estimate, velocity]
      properties:
        id:
          type: string
        t:
          type: array
          description: Times, s.
          items:
            type: number
        'true':
          type: array
          description: True position at t[i], m.
          items:
            $ref: '#/components/schemas/NullablePoint'
        gps:
          type: array
          description: GPS fix taken at t[i], m.
          items:
            $ref: '#/components/schemas/NullablePoint'
        estimate:
          type: array
          description: Filter estimate after the fix at t[i], m.
          items:
            $ref: '#/components/schemas/NullablePoint'
        velocity:
          type: array
          description: Command flown over [t[i], t[i+1]], m/s.
          items:
            $ref: '#/components/schemas/NullablePoint'
    PairDiagnostic:
      type: object
      additionalProperties: false
      required: [t, a, b, lambda, required, sigma, d_th, planned_distance, true_distance, planned_probability, binding]
      properties:
        t:
          type: number
          description: Time the plan was made, s; distances are at t + tau.
        a:
          type: string
        b:
          type: string
        lambda:
          type: number
          description: m
        required:
          type: number
          description: Required mean separation, m.
        sigma:
          type: number
          description: Relative per-axis sigma s, m.
        d_th:
          type: number
          description: r_a + r_b, m.
        planned_distance:
          type: number
          description: m
        true_distance:
          type: number
          description: m
        planned_probability:
          type: number
          description: Collision probability of the planned means, correct Rice law.
        binding:
          type: boolean
        requirement:
          $ref: '#/components/schemas/RequirementSource'
    RuleSwitches:
      type: object
      description: >-
        Switches of the controller's rules (docs/method.md, "Rules"), each on by default; those
        marked qp act only under method qp. Echoed in results only when one is off. The landing
        order's switch is `arrival_priority`, the swap plan's `planner.swap_plan`, the roundabout's
        `planner.roundabout_deg: 0`.
      additionalProperties: false
      properties:
        single_fix:
          type: boolean
          description: The direction-free distance while either estimate rests on one GPS fix (`gps`, marcum-q1). Default true.
          default: true
        young_filter:
          type: boolean
          description: qp, marcum-q1. While either filter has averaged at most 4 fixes, the required distance is at least D_th + Phi^-1(1 - epsilon) s. Default true.
          default: true
        critical_path:
          type: boolean
          description: qp. UAVs whose straight flight is within a step of the fleet's longest weigh slowing 9 times turning. Default true.
          default: true
        swap_look_ahead:
          type: boolean
          description: qp. In a symmetric swap without a swap plan, the rows look at least 15 s ahead. Default true.
          default: true
        stall_rule:
          type: boolean
          description: qp. A UAV that has not gained on its target for 5 steps may step back and turns by 75 degrees. Default true.
          default: true
        sides_unknown:
          type: boolean
          description: qp. A pair whose estimates cannot tell which side each is on moves as one. Default true.
          default: true
        no_closing_rows:
          type: boolean
          description: qp. A pair inside its required distance may not close during the step. Default true.
          default: true
        intruder:
          type: boolean
          description: The cooperative UAVs keep clear of non-cooperative ones. Off only to compare (the fleet then flies as if they were not there). Default true.
          default: true
        opposed_flows:
          type: boolean
          description: Over obstacles. Each route leg that runs against an earlier-planned route's leg within 8 m while both are due there costs the later route 3 m, and the routes planned in one step are planned twice, so that opposite flows through one crossing take different streets. Default false.
          default: false
    RequirementSource:
      type: string
      description: >-
        What set the pair's required separation (docs/method.md, "Rules"): the paper's lambda, the
        bodies D_th when larger, the fixed margin, the direction correction under `filter`, or the
        single-fix or young-filter rule. Present with `output.rules` in results, always in session steps.
      enum: [lambda, bodies, margin, direction_lean, direction_free, single_fix, young_filter]
    RulesFired:
      type: object
      description: >-
        The controller's rules that fired in the step (docs/method.md, "Rules"), each with the
        number of UAVs or pairs it acted on (swap_look_ahead: 1); rules that did not fire are left out.
      propertyNames:
        enum: [single_fix, young_filter, landing_order, critical_path, swap_look_ahead, swap_plan, stall_rule, sides_unknown, roundabout, route, keep_out, escape, intruder, lost_track]
      additionalProperties:
        type: integer
        minimum: 1
    QpStage:
      description: >-
        qp: the stage of its fallback chain that answered the step (docs/method.md, "Fallback
        chain"); null for the other methods and for a step no solver ran.
      oneOf:
        - type: string
          enum: [look-ahead rows, step horizon, without no-closing rows, inside pairs held, slack, hover, previous velocities]
        - type: 'null'
    SafetyDistanceRequest:
      type: object
      additionalProperties: false
      required: [epsilon, sigma, d_th]
      properties:
        epsilon:
          type: number
          description: Allowed collision probability, in [1e-12, 1), as a scenario's epsilon.
          minimum: 1.0e-12
          exclusiveMaximum: 1
          examples: [0.01]
        sigma:
          description: >-
            Per-axis GPS sigma of the two UAVs, m, each in [1e-9, 1e6] as a UAV's sigma; one number
            means both.
          oneOf:
            - type: number
              minimum: 1.0e-9
              maximum: 1000000
            - type: array
              prefixItems:
                - type: number
                  minimum: 1.0e-9
                  maximum: 1000000
                - type: number
                  minimum: 1.0e-9
                  maximum: 1000000
              minItems: 2
              maxItems: 2
              items: false
          examples:
            - [1.0, 1.0]
        d_th:
          type: number
          description: Collision distance r_a + r_b, m, in (0, 1e6].
          exclusiveMinimum: 0
          maximum: 1000000
          examples: [1.0]
    SafetyDistance:
      type: object
      additionalProperties: false
      required: [lambda, sigma_rel, p_at_zero, has_root]
      properties:
        lambda:
          type: number
          description: Mean separation at which the collision probability equals epsilon, m; 0 without a root.
          minimum: 0
        sigma_rel:
          type: number
          description: s = sqrt(sigma_a^2 + sigma_b^2), m.
          exclusiveMinimum: 0
        p_at_zero:
          type: number
          description: Collision probability with both means at the same point, 1 - exp(-d_th^2 / (2 s^2)).
          minimum: 0
          maximum: 1
        has_root:
          type: boolean
          description: False when epsilon >= p_at_zero; then lambda is 0.
    Health:
      type: object
      additionalProperties: false
      required: [status, version]
      properties:
        status:
          type: string
          enum: [ok]
        version:
          type: string
          description: The server's version.
    FieldError:
      type: object
      additionalProperties: false
      required: [path, message]
      properties:
        path:
          type: string
          description: The field in JSON spelling (`uavs[3].sigma`), a query parameter or header name, or empty for the whole body.
        message:
          type: string
          description: A full sentence naming the field.
    Problem:
      type: object
      description: RFC 9457 problem details.
      additionalProperties: false
      required: [type, title, status, detail, errors]
      properties:
        type:
          type: string
          format: uri
          description: Identifies the kind of problem, e.g. urn:ecaso:problem:invalid-input.
        title:
          type: string
        status:
          type: integer
          minimum: 400
          maximum: 599
        detail:
          type: string
        errors:
          type: array
          description: Every bad field; empty when the problem is not about the request's content.
          items:
            $ref: '#/components/schemas/FieldError'
    SessionPoint:
      type: array
      description: >-
        A position [x, y], m, each coordinate at most 1e7 in magnitude; in a session with `frame`,
        [lon, lat] in degrees (lon in [-180, 180], lat in [-90, 90]) at most 100 km from
        frame.origin, else 422 naming the field. In a 3D session (created with 3-coordinate
        targets and `altitude`) every position has three numbers, [x, y, z] or [lon, lat,
        altitude], the altitude in m passed through as given (a target's inside `altitude`); a
        position with the other count is a 422 naming it.
      minItems: 2
      maxItems: 3
      items:
        type: number
        minimum: -10000000
        maximum: 10000000
      examples:
        - [12.5, -3.0]
        - [12.5, -3.0, 40.0]
    AnswerPoint:
      type: array
      description: >-
        A session's position or velocity as its answers write it: [x, y] m (m/s), or [lon, lat]
        in degrees with `frame` (velocities stay m/s east-north); in a 3D session a third number
        follows, the altitude, m (a velocity's climb rate, m/s).
      minItems: 2
      maxItems: 3
      items:
        type: number
      examples:
        - [12.5, -3.0]
        - [12.5, -3.0, 40.0]
    PositionCovariance:
      type: array
      description: The filter's position covariance [[var_x, cov_xy], [cov_xy, var_y]], m^2.
      minItems: 2
      maxItems: 2
      items:
        type: array
        minItems: 2
        maxItems: 2
        items:
          type: number
    SessionUav:
      type: object
      description: A UAV of a session. No true start is needed; the first fix initialises its filter.
      additionalProperties: false
      required: [id]
      # A non-cooperative UAV takes no commands and needs no target.
      if:
        required: [cooperative]
        properties:
          cooperative:
            const: false
      else:
        required: [target]
        properties:
          target: true
      properties:
        id:
          type: string
          description: Unique in the session, non-empty.
          minLength: 1
          examples: [U1]
        start:
          description: Optional, m. The first fix initialises the filter either way; a declared start lets a symmetric swap of 16 or more UAVs fly a swap plan from it (planner.swap_plan), and a scenario's UAV list can be sent as it is.
          $ref: '#/components/schemas/SessionPoint'
        target:
          $ref: '#/components/schemas/SessionPoint'
        radius:
          type: number
          description: Body radius r, m, in (0, 1e6], as a scenario's UAV. Default 0.5.
          exclusiveMinimum: 0
          maximum: 1000000
          default: 0.5
        sigma:
          type: number
          description: GPS standard deviation per axis, m, in [1e-9, 1e6], as a scenario's UAV. Default 1.
          minimum: 1.0e-9
          maximum: 1000000
          default: 1.0
        v_max:
          type: number
          description: Speed limit, m/s, in (0, 1000], as a scenario's UAV. Default 5.
          exclusiveMinimum: 0
          maximum: 1000
          default: 5.0
        sigma_vertical:
          type: number
          description: 3D sessions only, as a scenario's UAV. GPS standard deviation of altitude, m, in [1e-9, 1e6]. Default 1.5 sigma.
          minimum: 1.0e-9
          maximum: 1000000
        v_max_vertical:
          type: number
          description: 3D sessions only (a 422 in 2D), as a scenario's UAV. Climb and descent rate limit, m/s, in (0, 1000]. Default 2.
          exclusiveMinimum: 0
          maximum: 1000
          default: 2.0
        waypoints:
          $ref: '#/components/schemas/Waypoints'
        on_arrival:
          $ref: '#/components/schemas/OnArrival'
        cooperative:
          type: boolean
          description: >-
            False for traffic that takes no commands (another operator's drone, a lost link): the
            controller tracks it with a constant-velocity filter and the cooperative UAVs keep clear
            of it (docs/method.md, "Non-cooperative traffic"). It needs no target: a session takes
            none; in a mission the world flies it along its waypoints, then to its target if given,
            straight at v_max, and it leaves at the last (a mission needs waypoints or a target);
            its arrival is not part of completion. Default true.
          default: true
    SessionCreate:
      type: object
      description: >-
        The fleet and the scenario's control settings; every key but `uavs` has the scenario's
        default, and each is checked as a scenario's. With `frame` every position in and out of
        the session is [lon, lat] in degrees (velocities stay m/s east-north), and `zones` may be
        given.
      additionalProperties: false
      required: [uavs]
      properties:
        name:
          type: string
          description: Label. Default "scenario".
          default: scenario
        epsilon:
          type: number
          description: Allowed collision probability per pair and step, in [1e-12, 1). Default 0.01. Exclusive with `risk.mission`.
          minimum: 1.0e-12
          exclusiveMaximum: 1
          default: 0.01
        risk:
          $ref: '#/components/schemas/MissionRisk'
        tau:
          type: number
          description: Step, s, in [0.001, 3600]. Default 1.
          minimum: 0.001
          maximum: 3600
          default: 1.0
        arrival_tolerance:
          type: number
          description: A UAV whose planned end of step is this close to its target has arrived, m, in [0, 1e6]. Default 0.1.
          minimum: 0
          maximum: 1000000
          default: 0.1
        stall_steps:
          type: integer
          description: Steps in which no UAV arrived and none got closer to its target (by its estimate) than its last mark by more than max(0.5 m, 3 sigma of the estimate), before the answers' `status` says `deadlock`, as a mission's would, 1 to 1000000. The session goes on; progress (a new target, say) clears it. Default 20.
          minimum: 1
          maximum: 1000000
          default: 20
        arrival_priority:
          type: boolean
          description: As a scenario's. When two targets lie closer than the pair's required separation plus 1 m, the lower-indexed UAV lands first and the other holds at that distance from its target until it has; false lets both hover short of their targets (a jam the stall detector reports). Default true.
          default: true
        step_deadline:
          type: number
          description: >-
            Wall clock a step must answer within, s, in [0.001, 3600], counted from the worker's
            start of the step: planning stops at 0.8 of it (filters, rules, the swap plan's search
            and every cluster's solve share that; the tighter of it and `planner.step_time_limit`
            applies), the rest being kept for the answer's text and the store's commit. Past it the
            step still answers a safe plan and says so (`solver.deadline_hit`,
            `solver.deadline_fallback`). Sessions only: a mission refuses it. Default tau / 2.
          minimum: 0.001
          maximum: 3600
        pairs:
          $ref: '#/components/schemas/AnswerPairs'
        planner:
          $ref: '#/components/schemas/PlannerSettings'
        filter:
          $ref: '#/components/schemas/SessionFilter'
        obstacle_epsilon:
          $ref: '#/components/schemas/ObstacleEpsilon'
        frame:
          $ref: '#/components/schemas/GeoFrame'
        dimensions:
          type: integer
          description: >-
            2 or 3, as a scenario's: optional, the count of the first UAV position sets it. A 3D
            session needs `altitude`, takes the settings a 3D mission takes (the same 422s naming
            the field), and every fix, target and answer position has three numbers.
          minimum: 2
          maximum: 3
        altitude:
          $ref: '#/components/schemas/AltitudeBand'
        obstacles:
          type: array
          description: >-
            The session's obstacles in its frame, checked as a scenario's. PATCH adds and removes
            them mid-flight. Default none.
          items:
            $ref: '#/components/schemas/Obstacle'
        zones:
          $ref: '#/components/schemas/Zones'
        uavs:
          type: array
          description: 1 to the server's `--max-uavs` (default 256) UAVs.
          minItems: 1
          maxItems: 256
          items:
            $ref: '#/components/schemas/SessionUav'
    SessionFilter:
      type: object
      additionalProperties: false
      properties:
        process_noise:
          type: number
          description: Process noise q, (m/s^2)^2, in [0, 1e6]; Q = q G G^T. Default 0 (the paper's).
          minimum: 0
          maximum: 1000000
          default: 0.0
        intruder_process_noise:
          type: number
          description: The process noise q of a non-cooperative UAV's constant-velocity track, (m/s^2)^2, in [0, 1e6]. Default 1.
          minimum: 0
          maximum: 1000000
          default: 1.0
        fix_monitor:
          type: boolean
          description: >-
            Test each fix against the filter's prediction (docs/method.md, "Fix monitor": the sum of
            the last 5 normalised innovations squared against the chi-square(10) quantile at a
            false-alarm rate of 1e-3 per test). A UAV that fails is flagged and treated as
            non-cooperative until it passes again. Default false.
          default: false
        preflight_fixes:
          type: integer
          description: >-
            Fixes each UAV of the create request took at rest on its pad before the session's first
            step, in [1, 3600]: the first step's fix of such a UAV must be their mean, and its filter
            starts from P0 = sigma^2 / n (docs/method.md, "Pre-flight fixes"). A UAV first fixed at a
            later step starts from one fix. Default 1.
          minimum: 1
          maximum: 3600
          default: 1
    SessionUavState:
      type: object
      additionalProperties: false
      required: [id, radius, sigma, v_max, state, estimate, covariance, last_velocity]
      properties:
        id:
          type: string
        target:
          description: Absent for a non-cooperative UAV declared without one.
          $ref: '#/components/schemas/AnswerPoint'
        radius:
          type: number
        sigma:
          type: number
        v_max:
          type: number
        sigma_vertical:
          type: number
          description: Present in a 3D session; the resolved value, m.
        v_max_vertical:
          type: number
          description: Present in a 3D session, m/s.
        altitude_variance:
          description: Present in a 3D session. The altitude filter's variance, m^2; null before the first fix.
          type: [number, 'null']
          minimum: 0
        state:
          type: string
          description: '`awaiting_first_fix` (the next step must include its fix), `flying`, or `arrived` (out of the plan until a new target).'
          enum: [awaiting_first_fix, flying, arrived]
        estimate:
          description: The filter's position, in the session's frame; null before the first fix.
          oneOf:
            - $ref: '#/components/schemas/AnswerPoint'
            - type: 'null'
        covariance:
          description: The filter's position covariance, m^2; null before the first fix.
          oneOf:
            - $ref: '#/components/schemas/PositionCovariance'
            - type: 'null'
        last_velocity:
          description: The last commanded velocity, m/s east-north(-up) in either frame ([0, 0] before the first step); a non-cooperative UAV's track velocity.
          $ref: '#/components/schemas/AnswerPoint'
        risk:
          type: number
          minimum: 0
          description: Present for a cooperative UAV. Its part of the session's risk ledger so far.
        velocity_estimate:
          description: Present for a tracked non-cooperative UAV. Its track's velocity, m/s east-north.
          $ref: '#/components/schemas/Point'
        waypoints:
          $ref: '#/components/schemas/Waypoints'
        on_arrival:
          $ref: '#/components/schemas/OnArrival'
        cooperative:
          type: boolean
          description: >-
            False for traffic that takes no commands (another operator's drone, a lost link): the
            controller tracks it with a constant-velocity filter and the cooperative UAVs keep clear
            of it (docs/method.md, "Non-cooperative traffic"). It needs no target: a session takes
            none; in a mission the world flies it along its waypoints, then to its target if given,
            straight at v_max, and it leaves at the last (a mission needs waypoints or a target);
            its arrival is not part of completion. Default true.
          default: true
    SessionState:
      type: object
      additionalProperties: false
      required: [id, name, next_step, tau, arrival_tolerance, stall_steps, arrival_priority, step_deadline, planner, filter, uavs, risk, all_arrived, status, stalled_steps, idle_ttl_s]
      properties:
        id:
          type: string
          description: The session's id, as in its path.
        name:
          type: string
        next_step:
          type: integer
          description: The step number the session expects next.
          minimum: 0
        epsilon:
          type: number
          description: Absent with a mission budget.
        tau:
          type: number
          description: s.
        arrival_tolerance:
          type: number
          description: m.
        stall_steps:
          type: integer
        arrival_priority:
          type: boolean
        step_deadline:
          type: number
          description: The resolved step deadline, s (tau / 2 unless set at create).
        pairs:
          description: Present when the answers list every pair (`all` at create).
          $ref: '#/components/schemas/AnswerPairs'
        planner:
          $ref: '#/components/schemas/PlannerSettings'
        filter:
          $ref: '#/components/schemas/SessionFilter'
        frame:
          $ref: '#/components/schemas/GeoFrame'
        dimensions:
          type: integer
          description: Present (3) in a 3D session.
          const: 3
        altitude:
          $ref: '#/components/schemas/AltitudeBand'
        obstacle_epsilon:
          type: number
          description: Present when the session has obstacles or waypoints; the resolved value.
        obstacles:
          type: array
          description: >-
            Present with obstacle_epsilon. The session's obstacles now, as PATCH left them, in its
            frame; a zone's pieces are among them, under their obstacle names.
          items:
            $ref: '#/components/schemas/Obstacle'
        zones:
          type: array
          description: Present with `frame`. The names of the zones now active (what `zones.remove` takes), in order.
          items:
            type: string
        uavs:
          type: array
          items:
            $ref: '#/components/schemas/SessionUavState'
        risk:
          type: object
          additionalProperties: false
          required: [total, over_epsilon, first_over_epsilon]
          description: The risk ledger so far (docs/method.md, "Risk ledger"); each cooperative UAV's part is its `risk`.
          properties:
            total:
              type: number
              minimum: 0
            over_epsilon:
              type: integer
              minimum: 0
            first_over_epsilon:
              type: [number, 'null']
            budget:
              type: object
              additionalProperties: false
              required: [mission, remaining, overrun, kept, not_kept]
              description: With a mission budget. `kept` is true while the ledger so far is at most mission.
              properties:
                mission:
                  type: number
                remaining:
                  type: number
                overrun:
                  type: number
                  minimum: 0
                kept:
                  type: boolean
                not_kept:
                  type: integer
                  minimum: 0
        all_arrived:
          type: boolean
        status:
          $ref: '#/components/schemas/SessionStatus'
        stalled_steps:
          $ref: '#/components/schemas/StalledSteps'
        idle_ttl_s:
          type: number
          description: The session is deleted after this long without a request, s.
    Fix:
      type: object
      description: One UAV's GPS fix.
      additionalProperties: false
      required: [id, position]
      properties:
        id:
          type: string
        position:
          $ref: '#/components/schemas/SessionPoint'
        velocity:
          description: >-
            Only for a non-cooperative UAV: its reported velocity, m/s, speed at most 1000, taken
            with a per-axis sigma of its sigma / tau. A cooperative UAV's velocity is its command (422).
          $ref: '#/components/schemas/Point'
    StepRequest:
      type: object
      additionalProperties: false
      required: [step, fixes]
      properties:
        step:
          type: integer
          description: The next step number, 0 first.
          minimum: 0
        fixes:
          type: array
          description: At most one fix per UAV; a UAV left out is predicted without an update, except one awaiting its first fix.
          items:
            $ref: '#/components/schemas/Fix'
    UavCommand:
      type: object
      additionalProperties: false
      required: [id, velocity, estimate, covariance, fix, arrived, risk]
      properties:
        id:
          type: string
        risk:
          type: number
          minimum: 0
          description: Its part of the session's risk ledger so far, this step included (docs/method.md, "Risk ledger").
        velocity:
          description: >-
            Commanded velocity over the next tau, m/s east-north in either frame; always finite,
            within v_max. In a 3D session [vx, vy, vz], the climb rate vz within v_max_vertical.
          $ref: '#/components/schemas/AnswerPoint'
        estimate:
          description: The filter's position after this step's fix (or prediction), in the session's frame; [x, y, z] in 3D.
          $ref: '#/components/schemas/AnswerPoint'
        covariance:
          $ref: '#/components/schemas/PositionCovariance'
        altitude_variance:
          type: number
          minimum: 0
          description: Present in a 3D session. The altitude filter's variance after this step's fix (or prediction), m^2; `covariance` is the horizontal one's.
        fix:
          type: boolean
          description: False when the UAV had no fix this step and was predicted without an update.
        arrived:
          type: boolean
          description: This command ends the step within arrival_tolerance of the target; the UAV then leaves the plan.
        flagged:
          type: boolean
          description: Present when the session's filter.fix_monitor is on. Its fixes failed the fix monitor's test; the others keep clear of its track as of a non-cooperative UAV's, and it still gets its command.
        next_waypoint:
          type: integer
          minimum: 0
          description: Present when the session has obstacles or waypoints. Index of the waypoint it flies to; the number of its waypoints once all are passed.
        escaping:
          type: boolean
          description: Present with next_waypoint. Its estimate is inside an obstacle's keep-out region (one added mid-flight, say), and it leaves by the shortest way out.
        unreachable:
          type: boolean
          description: Present with next_waypoint. No route around the obstacles reaches its next waypoint or target.
    IntruderTrack:
      type: object
      additionalProperties: false
      required: [id, estimate, velocity_estimate, covariance, fix, avoided_by]
      properties:
        id:
          type: string
        estimate:
          description: The track's position after this step's fix (or prediction), m.
          $ref: '#/components/schemas/Point'
        velocity_estimate:
          description: The track's velocity, m/s, which the plan assumes it keeps.
          $ref: '#/components/schemas/Point'
        covariance:
          $ref: '#/components/schemas/PositionCovariance'
        fix:
          type: boolean
          description: False when it had no fix this step and was predicted without an update.
        avoided_by:
          type: integer
          minimum: 0
          description: Cooperative UAVs given a row against it this step.
        lost:
          type: boolean
          description: >-
            Present (true) once the track, predicted without fixes, has a position sigma over 10
            times its fixes' sigma (the lost_track rule): it is no longer avoided (avoided_by 0) and
            its estimate is its last prediction; its next fix starts it again as a first fix.
    ConflictPair:
      type: object
      description: A pair whose separation constraint was in this step's problem.
      additionalProperties: false
      required: [a, b, lambda, required, sigma, planned_distance, requirement]
      properties:
        a:
          type: string
        b:
          type: string
        lambda:
          type: number
          description: Safety distance, m.
        required:
          type: number
          description: Required planned separation at t + tau, m.
        sigma:
          type: number
          description: Per-axis sigma of the relative position, m.
        planned_distance:
          type: number
          description: Separation of the planned means at t + tau, m.
        requirement:
          $ref: '#/components/schemas/RequirementSource'
    StepSolver:
      type: object
      additionalProperties: false
      required: [method, status, objective, gap, nodes, iterations, budget_hit, wall_clock_hit, solve_ms, stage, deadline_hit, deadline_fallback, deadline_hovering]
      properties:
        method:
          type: string
          enum: [miqp, nlp, linearized, qp, fixed-margin, none]
        status:
          type: string
          description: '`idle` when no UAV was active.'
          enum: [optimal, budget_reached, fallback, failed, idle]
        objective:
          type: number
          description: Sum over UAVs of |p + v tau - T|^2, m^2.
        gap:
          type: number
        nodes:
          type: integer
        iterations:
          type: integer
        budget_hit:
          type: boolean
        wall_clock_hit:
          type: boolean
        solve_ms:
          type: number
          description: Wall time of the solve, ms; the answer's only field that is not reproducible.
        stage:
          $ref: '#/components/schemas/QpStage'
        deadline_hit:
          type: boolean
          description: The step's wall clock (`step_deadline`, or `planner.step_time_limit`) cut it short; the answer is still safe (`deadline_fallback`).
        deadline_fallback:
          type: [string, 'null']
          description: >-
            What a cut step answered with; null when it was not cut. `no_swap_plan`: the swap
            plan's search ran out of time and the step was planned without one. `best_so_far`:
            qp's refinement stopped at its last answer that passed the exact check of the rows.
            `previous_velocities`: a cluster not planned in time flies its UAVs' previous commands,
            which were checked to keep this step's rows over the whole step (the least distance of
            each pair's linear relative motion, speed, progress, keep-out). `hover`: the clusters not planned in time hover (v = 0 keeps every pair's distance,
            so a pair outside its circle stays outside over the whole step, one inside does not
            close, and every obstacle row that holds at the start holds); the other UAVs fly their
            plans. The worst that happened is named.
          enum: [no_swap_plan, best_so_far, previous_velocities, hover, null]
        deadline_hovering:
          type: integer
          minimum: 0
          description: UAVs that hover because the clock left their cluster unplanned and their previous commands would not keep its rows.
    StepAnswer:
      type: object
      additionalProperties: false
      required: [step, t, command_valid_for, uavs, pairs, pairs_total, solver, rules, risk, all_arrived, status, stalled_steps]
      properties:
        step:
          type: integer
          minimum: 0
        t:
          type: number
          description: step * tau, s.
        command_valid_for:
          type: number
          exclusiveMinimum: 0
          description: >-
            How long each command of this answer stays valid, s: tau, the step the plan was made
            for. A UAV that has no newer command by then hovers (velocity 0) and keeps resending
            the step (a resend with the same body is answered again, also after a restart).
        uavs:
          type: array
          description: Every cooperative UAV active at the start of the step, in the session's order.
          items:
            $ref: '#/components/schemas/UavCommand'
        intruders:
          type: array
          description: Present when the session has non-cooperative UAVs. Each one's track this step; it gets no command.
          items:
            $ref: '#/components/schemas/IntruderTrack'
        pairs:
          type: array
          description: >-
            The pairs of the plan whose planned distance is at most 1.1 times their required
            distance (their constraint binds or nearly binds), in the plan's order; every pair of
            the plan with `pairs: all` at create.
          items:
            $ref: '#/components/schemas/ConflictPair'
        pairs_total:
          type: integer
          minimum: 0
          description: The pairs whose separation constraint was in the plan, listed or not.
        solver:
          $ref: '#/components/schemas/StepSolver'
        rules:
          $ref: '#/components/schemas/RulesFired'
        risk:
          type: object
          additionalProperties: false
          required: [step, total, over_epsilon, first_over_epsilon]
          description: >-
            The risk ledger (docs/method.md, "Risk ledger"): this step's bounds on the probability
            of a contact, given the estimates, summed over its pairs, obstacles and tracks, and
            the session's sum so far.
          properties:
            step:
              type: number
              minimum: 0
            total:
              type: number
              minimum: 0
            over_epsilon:
              type: integer
              minimum: 0
              description: The session's events so far whose bound exceeded their per-step epsilon.
            first_over_epsilon:
              type: [number, 'null']
              description: The first step with such an event, s; null when none.
            budget:
              type: object
              additionalProperties: false
              required: [mission, step_epsilon, share, limit, borrowed, remaining, overrun, step_kept, reason, kept, not_kept]
              description: >-
                With a mission budget (docs/method.md, "Mission budget"): the per-event epsilon
                this step was planned at, its share of the budget, and what is left after it.
              properties:
                mission:
                  type: number
                step_epsilon:
                  type: number
                share:
                  type: number
                limit:
                  type: number
                  description: The most this step may spend and be kept, the larger of its share and a quarter of the budget left.
                borrowed:
                  type: boolean
                  description: The step spent more than its share and was kept within its limit.
                remaining:
                  type: number
                overrun:
                  type: number
                  minimum: 0
                step_kept:
                  type: boolean
                reason:
                  description: Why this step exceeded its limit; null when it did not.
                  oneOf:
                    - $ref: '#/components/schemas/BudgetShortfall'
                    - type: 'null'
                kept:
                  type: boolean
                  description: The session's ledger so far is at most mission.
                not_kept:
                  type: integer
                  minimum: 0
        all_arrived:
          type: boolean
        status:
          $ref: '#/components/schemas/SessionStatus'
        stalled_steps:
          $ref: '#/components/schemas/StalledSteps'
    AnswerPairs:
      type: string
      description: >-
        Which pairs each step's answer lists: `binding` those whose planned distance is at most
        1.1 times their required distance, `all` every pair of the plan (answers grow with the
        pairs in range: about 170 bytes a pair). Default binding.
      enum: [binding, all]
      default: binding
    SessionStatus:
      type: string
      description: >-
        The fleet as a mission's `status` would call it. `completed`: every UAV has arrived.
        `deadlock`: the last `stall_steps` steps in a row saw no UAV arrive and none get closer to
        its target (by its estimate) than its last mark by more than max(0.5 m, 3 sigma of the
        estimate), the rule that ends a mission with status `deadlock`. A session goes on: its next
        progress (a new target, say) makes it `flying` again. `flying` otherwise.
      enum: [flying, completed, deadlock]
    StalledSteps:
      type: integer
      description: Steps in a row without progress by the stall rule, 0 after a step with progress; `status` is `deadlock` from `stall_steps` on.
      minimum: 0
    SessionPatch:
      type: object
      additionalProperties: false
      minProperties: 1
      properties:
        join:
          type: array
          items:
            $ref: '#/components/schemas/SessionUav'
        leave:
          type: array
          description: Ids of UAVs that leave the session.
          items:
            type: string
        targets:
          type: array
          items:
            type: object
            additionalProperties: false
            required: [id, target]
            properties:
              id:
                type: string
              target:
                $ref: '#/components/schemas/SessionPoint'
        obstacles:
          type: object
          description: >-
            Obstacles removed (by name; an unknown name, or a zone's piece, is a 422 naming it) and
            added, in the session's frame; the new list is checked as a create's (unique names
            over obstacles and zones, geometry), and errors name an added one by its place
            (`obstacles.add[0].polygon[2]`).
          additionalProperties: false
          minProperties: 1
          properties:
            add:
              type: array
              items:
                $ref: '#/components/schemas/Obstacle'
            remove:
              type: array
              items:
                type: string
        zones:
          type: object
          description: >-
            Only in a session with `frame` (else 422 naming `zones`). Zones removed by their name
            (a MultiPolygon's or multi-geometry zone's pieces all go; an unknown name is a 422
            naming it) and added, as a create's `zones`; added zones follow the obstacles in the
            session's list, and errors name them by their own path
            (`zones.add.features[0].geometry.coordinates[0][3]`).
          additionalProperties: false
          minProperties: 1
          properties:
            add:
              $ref: '#/components/schemas/Zones'
            remove:
              type: array
              items:
                type: string
  examples:
    PaperScenario:
      summary: The paper's Fig. 2 layout, 8 UAVs crossing a 100 m square
      value:
        name: paper-8uav
        epsilon: 0.01
        tau: 1.0
        seed: 1
        max_steps: 2000
        area:
          min: [0, 0]
          max: [100, 100]
        planner:
          method: miqp
          separation: polygon
          faces: 8
        output:
          trajectories: false
        uavs:
          - {id: U1, start: [0, 0], target: [100, 100], radius: 0.5, sigma: 1.0, v_max: 5.0}
          - {id: U2, start: [100, 100], target: [0, 0], radius: 0.5, sigma: 1.0, v_max: 5.0}
          - {id: U3, start: [100, 0], target: [0, 100], radius: 0.5, sigma: 1.0, v_max: 5.0}
          - {id: U4, start: [0, 100], target: [100, 0], radius: 0.5, sigma: 1.0, v_max: 5.0}
          - {id: U5, start: [0, 50], target: [100, 50], radius: 0.5, sigma: 1.0, v_max: 5.0}
          - {id: U6, start: [100, 50], target: [0, 50], radius: 0.5, sigma: 1.0, v_max: 5.0}
          - {id: U7, start: [50, 0], target: [50, 100], radius: 0.5, sigma: 1.0, v_max: 5.0}
          - {id: U8, start: [50, 100], target: [50, 0], radius: 0.5, sigma: 1.0, v_max: 5.0}
    HeadOnScenario:
      summary: Two UAVs head-on, 20 m apart
      value:
        name: two-uav-head-on
        seed: 7
        planner:
          method: linearized
        output:
          trajectories: false
        uavs:
          - {id: A, start: [0, 0], target: [20, 0]}
          - {id: B, start: [20, 0], target: [0, 0]}
    HeadOnResult:
      summary: The head-on pair passing each other, from the HeadOnScenario example
      value:
        {
          "name": "two-uav-head-on",
          "status": "completed",
          "steps": 5,
          "mission_time": 5.0,
          "epsilon": 0.01,
          "tau": 1.0,
          "seed": 7,
          "planner": {
            "method": "linearized",
            "separation": "polygon",
            "faces": 8,
            "uncertainty": "gps",
            "chance_formula": "marcum-q1",
            "margin": 1.0,
            "step_time_limit": 10.0,
            "max_iterations": 300,
            "node_limit": 1000,
            "tree_iteration_limit": 150,
            "roundabout_deg": 20.0,
            "look_ahead": 3.0,
            "direction_correction": "direction-free",
            "paper_variants": []
          },
          "metrics": {
            "collisions": 0,
            "min_separation": 3.169700491049812,
            "min_clearance": 2.169700491049812,
            "extra_distance": 2.226199651780899,
            "straight_distance": 40.0,
            "chance_violations": 0,
            "safety_distance": 3.7362570177765697,
            "risk": {
              "total": 6.906516244506654e-06,
              "pairs": 6.906516244506654e-06,
              "obstacles": 0.0,
              "intruders": 0.0,
              "beyond_range": 1.776482112077702e-33,
              "worst_step": 4.691593819095656e-06,
              "worst_step_t": 2.0,
              "over_epsilon": 0,
              "first_over_epsilon": null
            },
            "solver": {
              "method": "linearized",
              "solves": 5,
              "failures": 0,
              "status_counts": {
                "optimal": 5,
                "budget_reached": 0,
                "fallback": 0,
                "failed": 0
              },
              "budget_hits": 0,
              "wall_clock_hits": 0,
              "max_gap": 0.0,
              "nodes": 0,
              "iterations": 23,
              "total_ms": 49.034027,
              "p50_ms": 9.062063,
              "max_ms": 24.291421
            },
            "estimation_rmse": {
              "gps": 1.4414149736584159,
              "filter": 1.0625197651820162
            }
          },
          "uavs": [
            {
              "id": "A",
              "arrived": true,
              "arrival_time": 5.0,
              "path_length": 21.26398263747645,
              "straight_distance": 20.0,
              "extra_distance": 1.263982637476449,
              "final_error": 0.754803881646298,
              "risk": 6.906516244506654e-06
            },
            {
              "id": "B",
              "arrived": true,
              "arrival_time": 5.0,
              "path_length": 20.96221701430445,
              "straight_distance": 20.0,
              "extra_distance": 0.96221701430445,
              "final_error": 0.7174819090678389,
              "risk": 6.906516244506654e-06
            }
          ],
          "collisions": [],
          "closest_approach": {
            "t": 2.1670533195537547,
            "a": "A",
            "b": "B",
            "position_a": [
              10.378356346465415,
              -1.6183492659280119
            ],
            "position_b": [
              9.642589557051247,
              1.4647738964767254
            ],
            "distance": 3.169700491049812
          }
        }
