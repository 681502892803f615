"""One JSON request to qpriod (urllib only); every failure is a QprioError with a one-line message."""

import json
import urllib.error
import urllib.parse
import urllib.request


class QprioError(Exception):
    def __init__(self, message, unreachable=False, status=0):
        super().__init__(message)
        self.unreachable = unreachable  # no answer at all (refused, timeout): do not try again
        self.status = status  # the HTTP status of an error answer, else 0


def project_path(project, route):
    """/api/v1/projects/<project>/<route>, the project name quoted as one path segment."""
    return "/api/v1/projects/%s/%s" % (urllib.parse.quote(project, safe=""), route)


class Api:
    def __init__(self, server, token, timeout):
        if "://" not in server:
            server = "http://" + server
        self.base = server.rstrip("/")
        self.token = token
        self.timeout = timeout

    def call(self, method, path, body=None):
        """(status, the answer's JSON); raises QprioError."""
        data = None if body is None else json.dumps(body).encode("utf-8")
        request = urllib.request.Request(self.base + path, data=data, method=method)
        request.add_header("Accept", "application/json")
        if data is not None:
            request.add_header("Content-Type", "application/json")
        if self.token:
            request.add_header("Authorization", "Bearer " + self.token)
        try:
            with urllib.request.urlopen(request, timeout=self.timeout) as response:
                return response.status, json.loads(response.read().decode("utf-8"))
        except urllib.error.HTTPError as e:
            message = ""
            try:
                error = json.loads(e.read().decode("utf-8")).get("error", {})
                message = "%s: %s" % (error.get("code", ""), error.get("message", ""))
            except Exception:
                pass
            raise QprioError("qpriod at %s answered %d %s" % (self.base, e.code, message), status=e.code) from None
        except (urllib.error.URLError, OSError) as e:
            reason = getattr(e, "reason", e)
            raise QprioError("cannot reach qpriod at %s: %s" % (self.base, reason), unreachable=True) from None
        except ValueError:
            raise QprioError("qpriod at %s answered something that is not JSON" % self.base) from None
